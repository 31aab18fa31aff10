# Fuzzy qualitative unit circle (eqs. 3-8): r orientation states, s translation states.
r: 16
s: 12
kappa0: 5.0
