# The official silhouettes instead of background subtraction (Weizmann's classification_masks.mat; the
# synthetic set's true silhouettes, to measure the tracker without the extraction): `-S extract=masks`. Everything else as in default.yaml.
defaults:
  - default
  - _self_
source: masks
