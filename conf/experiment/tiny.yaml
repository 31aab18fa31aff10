# @package _global_
# A tiny configuration for end-to-end tests and quick looks: `python -m stages.compose experiment=tiny`
# or `dvc exp run -S experiment=tiny`.
defaults:
  - override /synthetic: tiny

tracking:
  particles: 60
  runs: 1      # (tests/stages/test_pipeline.py tries 2 with dvc exp run)
  init:        # a cheaper initial pose search: the tiny run checks the plumbing, not the accuracy
    samples: 600
    rounds: 3
compute:
  n_jobs: 1
eval:
  permutations: 5
  n_jobs: 1
