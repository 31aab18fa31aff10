# The official silhouettes instead of background subtraction (Weizmann's classification_masks.mat):
# `-S extract=masks`. Everything else as in default.yaml.
defaults:
  - default
  - _self_
source: masks
