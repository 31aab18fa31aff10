# @package _global_
# The paper's method as it describes it (Chan & Liu 2009), each of our additions off:
# `dvc exp run -S experiment=paper` or `python -m stages.compose experiment=paper`.
# Where the paper is silent the reading of docs/paper-reading.md stands; the automatic initialisation
# stays (the paper initialises by hand). docs/decisions.md lists every key set here, what it gains and the ablation.
tracking:
  skeleton: half            # Sec. II-A: one arm and one leg, 5 DOF
  runs: 1                   # one track per sequence
  estimate: mean            # condensation's weighted particle mean
  damping: 1.0              # constant velocity plus Gaussian noise (Sec. II-B), the velocities kept whole
  refine: 0                 # no local search on the best particle
  arm_proposals: false      # no data-driven proposals: plain predict / weigh / resample (Sec. II-B)
  leg_proposals: false
  root_proposals: false
  smooth: 0                 # the filter's estimates as they are
  scale: sequence           # one body height per sequence (the hand-initialised model's)
  likelihood:
    w_thin: 0.0             # silhouette overlap both ways and edge distance only
  prior:                    # no pose prior beyond the joint limits
    hip: null
    knee: null
    elbow: null
    shoulder: null
    shoulder_tilt: 0.0
    arm_exclusion: 0.0
circle:
  orientation_offset: 0.0   # the states of eq. 6 as printed, cut at 0 = 2 pi
qnt:
  normalization: resample   # eq. 15 on tracks resampled to m frames
  translation: kinematics   # landmark states by fuzzy qualitative kinematics (eqs. 9-14)
  orientation_distance: circular  # the circle's states compared on it (docs/paper-reading.md §5)
  sides: tracked
  lost_frames: keep
  velocity: false           # the QNT's states only
  symmetry_weight: 0.0
  asymmetry_weight: 0.0
  hip_vertical_weight: 0.0
  trunk_weight: 1.0         # every state column weighs the same in the Euclidean metric
  arm_weight: 1.0
eval:
  hmm:
    sides: tracked
    lost_frames: keep
