# Fuzzy qualitative unit circle (eqs. 3-8): r orientation states, s translation states.
# r: number of orientation states over angle / 2 pi (eq. 3, the paper's 16); integer >= 2
r: 16
# s: number of translation states over distance from the hip / chain length (eq. 3, the paper's 12); integer >= 2
s: 12
# kappa0: core width of every state in units of its spread alpha (corrected eq. 6); > 0
kappa0: 5.0
# orientation_offset: turn of the orientation states in state spacings, in [0, 1): 0 puts a crossing on pi
# (upright trunk, straight knee and hip), 0.5 centres a state there (ours: docs/decisions.md#orientation-offset)
orientation_offset: 0.5
