# Qualitative normalised template (eq. 15).
m: 24
normalization: resample
velocity: true
