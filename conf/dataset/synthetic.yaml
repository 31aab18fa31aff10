# The embedded default dataset, rendered by the `synthesize` stage into data/synthetic.
name: synthetic
root: data/synthetic
# fail: stop at the first bad sequence; skip: leave it out and record why in reports/skipped.json
on_error: fail
# The keys below matter for real datasets only (see weizmann.yaml, kth.yaml); null here.
masks_file: null
activities: null
scenarios: null
default_scenario: null
sequences_file: null
whole_clips: false
activity_names: null
# combined datasets only (see kth_weizmann.yaml): parts -> sub-folders; null here
parts: null
# nothing to download: the synthesize stage renders this dataset
download: null
# Protocol sets (the paper's S1, S2, S3 and their synthetic counterparts).
sets:
  s1:
    activities: [walk, jog, run]
    train_environments: [A]
    test_environments: [A]
  s2:
    activities: [bend, walk, jack, jump, wave1, wave2]
    train_environments: [A]
    test_environments: [A]
  s3:
    activities: [walk, jog, run, wave1, wave2]
    train_environments: [A]
    test_environments: [B]
