# Condensation tracking (stage `track`).
particles: 400
seed: 0
n_jobs: 2
skeleton: full
