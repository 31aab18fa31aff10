# KTH + Weizmann, the paper's S3 (Sec. III-A, Table V): "all video streams of S1 and only the walking
# of S2", "the constructed walking QNT from dataset S1 is employed to recognize the walking data in S2
# and vice versa". One root holding both datasets, each in its own sub-folder (`parts`):
#   dvc exp run -S dataset=kth_weizmann -S dataset.root=/data -S extract=masks \
#               -S dataset.parts.weizmann=weizmann-dev      # when a folder is not named as below
# Each part is read by its own loader (fqhma/data/datasets.py) with the keys below: masks_file belongs to
# the Weizmann part, scenarios/default_scenario/sequences_file/activity_names to the KTH part.
# Sequence ids and subjects are prefixed with the part (kth_person01, weizmann_daria): nobody is in
# both datasets. Environments stay the parts' own: KTH scenario d1..d4, `weizmann`.
# Silhouettes: extract.source=video extracts both parts from video; extract.source=masks (`-S
# extract=masks`) takes the official masks of the part that has them (Weizmann) and extracts the
# other (KTH, video only) from video; data/silhouettes/index.parquet records each part's source.
name: kth_weizmann
root: data/kth_weizmann
# part (a dataset name: kth, weizmann) -> its sub-folder of root
parts:
  kth: kth
  weizmann: weizmann
# fail: stop at the first bad sequence; skip: leave it out and record why in reports/skipped.json
on_error: fail
# Weizmann part: official silhouettes, relative to its folder
masks_file: classification_masks.mat
# the S1 activities in the project's vocabulary; each part keeps those it has (Weizmann: walk, run;
# the paper's S3 uses only Weizmann's walk, its run is kept as a second cross-dataset class)
activities: [walk, jog, run]
# KTH part: 00sequences.txt (relative to its folder), scenarios (null: all), a clip without _d<K>
sequences_file: 00sequences.txt
# KTH part: true takes each clip as one sequence (no sequences_file); false: the file must list every clip
whole_clips: false
scenarios: [d1, d2, d3, d4]
default_scenario: d1
# KTH part: action names -> the project's vocabulary (Weizmann's walk/run are already in it)
activity_names:
  walking: walk
  jogging: jog
  running: run
  boxing: box
  handwaving: handwave
  handclapping: handclap
# download stage: each part's official files into its folder when absent (same as kth.yaml, weizmann.yaml)
download:
  kth:
    base_url: http://www.nada.kth.se/cvap/actions/
    files: [00sequences.txt, walking.zip, jogging.zip, running.zip]
  weizmann:
    base_url: http://www.wisdom.weizmann.ac.il/~vision/VideoAnalysis/Demos/SpaceTimeActions/DB/
    files: [classification_masks.mat, walk.zip, run.zip]
# Protocol sets. Splits stay subject-disjoint (eval.train_fraction of the training environments'
# subjects train, 50 permutations); across datasets the test subjects can never train anyway.
# Rules of stages/evaluate.py for cross-dataset sets: a class without training sequences (jog has no
# Weizmann template) cannot be recognised, so its test sequences are left out and counted in the
# metrics as untrained.<class>; a class without test sequences (jog on Weizmann) still competes as a
# template but has no rate (ccr.<class> null, ccr_mean averages the tested classes).
sets:
  # the paper's S1 on the KTH part (Table III): walk, jog, run, KTH subjects only
  s1:
    activities: [walk, jog, run]
    train_environments: [d1, d2, d3, d4]
    test_environments: [d1, d2, d3, d4]
  # S3, Table V's walking rate "86 %": templates of all three KTH classes recognise Weizmann's walking
  # (ccr.walk, the paper's figure) and running (ccr.run, not in the paper)
  s3_kth_to_weizmann:
    activities: [walk, jog, run]
    train_environments: [d1, d2, d3, d4]
    test_environments: [weizmann]
  # S3 "vice versa", Table V's "(86 %)": Weizmann's walk and run templates recognise KTH walking and
  # running (KTH jogging has no Weizmann template: left out, untrained.jog)
  s3_weizmann_to_kth:
    activities: [walk, jog, run]
    train_environments: [weizmann]
    test_environments: [d1, d2, d3, d4]
