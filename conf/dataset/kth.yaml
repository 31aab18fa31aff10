# KTH human actions (Schuldt, Laptev, Caputo 2004), the paper's S1. Clips
# person<NN>_<action>_d<K>[_uncomp].avi flat or in per-action folders; sequences_file (00sequences.txt)
# splits every clip into its repetitions and must list every clip (whole_clips: true does without it).
# KTH action names are mapped to the project's vocabulary by activity_names (sets use the mapped names).
name: kth
root: data/kth
# fail: stop at the first bad sequence; skip: leave it out and record why in reports/skipped.json
on_error: fail
# Weizmann-only key (see weizmann.yaml), null here
masks_file: null
# combined datasets only (see kth_weizmann.yaml): parts -> sub-folders; null here
parts: null
sequences_file: 00sequences.txt
# true: each clip is one sequence (no 00sequences.txt); false: sequences_file must list every clip
whole_clips: false
# scenarios d1 outdoors, d2 outdoors with scale variation, d3 other clothes, d4 indoors (null: all)
scenarios: [d1, d2, d3, d4]
# a clip name without _d<K> (person15_handwaving.avi) belongs to this scenario
default_scenario: d1
# extract only these (mapped) activities (null: all found)
activities: [walk, jog, run]
activity_names:
  walking: walk
  jogging: jog
  running: run
  boxing: box
  handwaving: handwave
  handclapping: handclap
download:
  base_url: http://www.nada.kth.se/cvap/actions/
  files: [00sequences.txt, walking.zip, jogging.zip, running.zip, boxing.zip, handwaving.zip,
          handclapping.zip]
sets:
  s1:
    activities: [walk, jog, run]
    train_environments: [d1, d2, d3, d4]
    test_environments: [d1, d2, d3, d4]
