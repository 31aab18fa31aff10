# The one place where configuration is edited. `python -m stages.compose` writes params.yaml from it;
# `dvc exp run -S key=value` composes it with overrides (Hydra grammar) before running.
defaults:
  - dataset: synthetic
  - synthetic: default
  - extract: default
  - tracking: default
  - circle: default
  - qnt: default
  - eval: default
  - compute: default
  - _self_
