# Evaluation protocol (stage `evaluate`).
seed: 0
permutations: 50
train_fraction: 0.5
