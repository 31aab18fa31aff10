# Weizmann human actions (Gorelick et al. 2005/2007), the paper's S2. Videos flat or in
# <action>/<subject>_<action>.avi folders; official silhouettes in masks_file (original_masks).
# Activities are the dataset's own names: bend jack jump pjump run side skip walk wave1 wave2
# (lena_walk1/lena_walk2 are repetitions 1 and 2 of walk).
name: weizmann
root: data/weizmann
# fail: stop at the first bad sequence; skip: leave it out and record why in reports/skipped.json
on_error: fail
masks_file: classification_masks.mat
# extract only these activities (null: all found)
activities: null
# KTH-only keys (see kth.yaml), null here
sequences_file: null
whole_clips: false
scenarios: null
default_scenario: null
activity_names: null
# combined datasets only (see kth_weizmann.yaml): parts -> sub-folders; null here
parts: null
# download stage: official files, fetched into `root` when absent (see fqhma/data/download.py)
download:
  base_url: http://www.wisdom.weizmann.ac.il/~vision/VideoAnalysis/Demos/SpaceTimeActions/DB/
  files: [classification_masks.mat, bend.zip, jack.zip, jump.zip, pjump.zip, run.zip, side.zip,
          skip.zip, walk.zip, wave1.zip, wave2.zip]
sets:
  s2:
    activities: [bend, walk, jack, jump, wave1, wave2]
    train_environments: [weizmann]
    test_environments: [weizmann]
  all10:
    activities: [bend, jack, jump, pjump, run, side, skip, walk, wave1, wave2]
    train_environments: [weizmann]
    test_environments: [weizmann]
