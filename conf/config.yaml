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
  - experiment: null   # a preset over the groups above: tiny | paper (conf/experiment/)
  - _self_
