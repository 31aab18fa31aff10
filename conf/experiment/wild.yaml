# @package _global_
# The synthetic data with what real video does (docs/synthetic.md), in full, and the walk/jog/run set
# on its four KTH-like environments (as s1 on A, with as many subjects):
# `python -m stages.compose experiment=wild` or `dvc exp run -S experiment=wild`.
defaults:
  - override /synthetic: wild

dataset:
  sets:
    s1_wild:
      activities: [walk, jog, run]
      train_environments: [outdoor, scale, clothes, indoor]
      test_environments: [outdoor, scale, clothes, indoor]
