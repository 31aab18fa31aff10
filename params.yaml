dataset:
  name: synthetic
  root: data/synthetic
  on_error: fail
  masks_file: null
  activities: null
  scenarios: null
  default_scenario: null
  sequences_file: null
  whole_clips: false
  activity_names: null
  parts: null
  download: null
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
  subjects: 9
  frames: 50
  frames_jitter: 8
  width: 180
  height: 144
  fps: 25.0
  codec: FFV1
  masks: true
  n_jobs: 2
  environments:
    A:
      activities:
      - walk
      - jog
      - run
      - bend
      - jack
      - jump
      - wave1
      - wave2
      repetitions: 2
      body_height: 66.0
      noise: 3.0
      blur: 0.0
      style: wall
    B:
      activities:
      - walk
      - jog
      - run
      - wave1
      - wave2
      repetitions: 1
      body_height: 54.0
      noise: 6.0
      blur: 0.7
      style: field
    outdoor:
      activities:
      - walk
      - run
      repetitions: 1
      subjects: 2
      body_height: 36.0
      noise: 5.0
      blur: 0.6
      style: ground
      ground: 0.8
      grey: true
      codec: mp4v
      body: figure
      outfit: plain
      shadow: 0.35
      shadow_length: 0.6
      shadow_direction: 160.0
      shadow_softness: 0.06
      shake: 0.4
      light_drift: 0.05
      edges: 1.0
      contrast: 35.0
    scale:
      activities:
      - walk
      - run
      repetitions: 1
      subjects: 2
      body_height: 44.0
      noise: 5.0
      blur: 0.6
      style: ground
      ground: 0.7
      grey: true
      codec: mp4v
      body: figure
      outfit: plain
      shadow: 0.55
      shadow_length: 2.0
      shadow_direction: 165.0
      shadow_softness: 0.02
      shake: 0.6
      light_drift: 0.05
      edges: 1.0
      contrast: 35.0
      depth_change: 1.8
      zoom: 1.6
    clothes:
      activities:
      - walk
      - run
      repetitions: 1
      subjects: 2
      body_height: 60.0
      noise: 5.0
      blur: 0.6
      style: ground
      ground: 0.8
      grey: true
      codec: mp4v
      body: figure
      outfit: varied
      shadow: 0.35
      shadow_length: 0.6
      shadow_direction: 120.0
      shadow_softness: 0.06
      shake: 0.4
      light_drift: 0.05
      edges: 1.0
      contrast: 35.0
    indoor:
      activities:
      - walk
      - run
      repetitions: 1
      subjects: 2
      body_height: 70.0
      noise: 4.0
      blur: 0.5
      style: room
      ground: 0.9
      grey: true
      codec: mp4v
      body: figure
      outfit: plain
      shadow: 0.55
      shadow_length: 0.9
      shadow_direction: 70.0
      shadow_softness: 0.08
      shake: 0.4
      light_drift: 0.08
      edges: 1.0
      contrast: 35.0
      exposure: 0.8
extract:
  source: video
  low: 18.0
  high: 30.0
  shadow_min: 0.3
  shadow_max: 0.97
  shadow_chroma: 4.0
  shadow_texture: 0.15
  shadow_texture_grey: 0.7
  shadow_uniform_grey: 0.06
  shadow_uniform_min: 0.7
  shadow_uniform_max: 0.95
  shadow_flat: 0.5
  shadow_flat_std: 2.5
  shadow_flat_noise: 1.3
  open_radius: 1
  close_radius: 2
  max_hole: 50
  min_area: 80
  reach: 0.5
  background_frames: 300
  illumination_window: 51
  repair_threshold: 60.0
  repair_threshold_min: 12.0
  repair_k: 5.0
  repair_copy_residual: 3.0
  repair_blur: 2.5
  repair_dilate: 5
  repair_margin: 30.0
  donors: 5
  donor_min_cc: 0.6
  donor_min_span: 0.3
  inplace: auto
  inplace_never_free: 0.1
  inplace_min_free: 3
  inplace_min_blob: 20
  inplace_grow: 4
  inplace_window: 2
  inplace_refine: none
  isolate_decoder: true
  decode_timeout: 300
tracking:
  particles: 400
  seed: 0
  runs: 3
  skeleton: full
  noise:
    translation: 1.0
    angle: 0.06
    trunk: 0.02
    translation_velocity: 0.5
    angle_velocity: 0.04
    wide_fraction: 0.0
    wide_factor: 4.0
  damping: 0.8
  likelihood:
    beta: 25.0
    w_bg: 1.0
    w_fg: 1.0
    w_edge: 0.5
    edge_clip: 8.0
    width_scale: 1.0
    w_thin: 1.0
    thin_radius: 0.03
    thin_scope: in_place
    off_image: background
  init:
    height_frames: 10
    start: height
    height: sequence
    height_percentile: 75.0
    head_width: 0.11
    samples: 3000
    rounds: 6
    keep: 60
    sweeps: 3
    grid: 24
    spread: 0.05
    pose: null
    facing: auto
    facing_travel: 0.5
    facing_slack: 0.1
    shape: true
  prior:
    hip: 1.05
    knee: 1.9
    shoulder: null
    elbow: 2.0
    scale: 0.25
    shoulder_tilt: 1.0
    arm_exclusion: 1.0
    arm_exclusion_scope: in_place
  limits: null
  shoulder_stop: level
  min_area: 20
  lost_iou: 0.2
  reinit_after: 5
  scale: auto
  scale_window: 25
  scale_range: 1.6
  scale_rate: 0.02
  scale_change: 0.1
  resample_threshold: 1.0
  resampling: systematic
  estimate: map
  layers: 1
  layer_noise: 0.5
  partitioned: false
  refine: 4
  refine_by: limb
  smooth: 7
  smooth_order: 2
  smooth_wrap: shoulders
  arm_proposals: true
  leg_proposals: true
  root_proposals: true
circle:
  r: 16
  s: 12
  kappa0: 5.0
  orientation_offset: 0.5
qnt:
  m: 24
  normalization: shift
  translation: tracked
  sides: sorted
  orientation_distance: circular
  lost_frames: drop
  velocity: true
  angular_velocity_mode: mean
  angular_velocity_scale: 0.3
  hip_speed_scale: 0.25
  velocity_weight: 2.0
  arm_velocity_weight: 0.75
  hip_speed_weight: 4.0
  symmetry_weight: 3.0
  symmetry_joints:
  - hip
  - knee
  trunk_weight: 3.0
  hip_vertical_weight: 1.5
  hip_vertical_scale: 0.05
  arm_weight: 0.5
  asymmetry_weight: 1.0
  asymmetry_joints:
  - hip
  - knee
  asymmetry_scale: 1.0
eval:
  seed: 0
  permutations: 50
  train_fraction: 0.5
  train_fractions:
  - 0.01
  - 0.2
  - 0.5
  methods:
  - qnt
  - hmm
  - fhmm
  - mhi
  n_jobs: 2
  verification: rival
  hmm:
    n_states: 4
    codebook_size: 64
    n_iter: 20
    tol: 0.01
    pseudocount: 0.1
    lost_frames: drop
    sides: sorted
  fhmm:
    lambdas:
    - -0.5
    - 0.0
    - 1.0
    - 4.0
    inner_folds: 3
  mhi:
    tau: 20
    shrinkage: 0.1
compute:
  executor: processes
  address: null
  n_jobs: 2
