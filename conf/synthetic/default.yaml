# Rendering of the embedded synthetic dataset (stage `synthesize`).
seed: 2009
size: default
