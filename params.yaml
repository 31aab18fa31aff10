dataset:
  name: synthetic
  root: data/synthetic
  on_error: fail
  sets:
    s1:
      activities:
      - walk
      - jog
      - run
      train_environments:
      - A
      test_environments:
      - A
    s2:
      activities:
      - bend
      - walk
      - jack
      - jump
      - wave1
      - wave2
      train_environments:
      - A
      test_environments:
      - A
    s3:
      activities:
      - walk
      - jog
      - run
      - wave1
      - wave2
      train_environments:
      - A
      test_environments:
      - B
synthetic:
  seed: 2009
  size: default
extract:
  source: video
tracking:
  particles: 400
  seed: 0
  n_jobs: 2
  skeleton: full
circle:
  r: 16
  s: 12
  kappa0: 5.0
qnt:
  m: 24
  normalization: resample
  velocity: true
eval:
  seed: 0
  permutations: 50
  train_fraction: 0.5
