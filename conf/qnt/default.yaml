# Qualitative normalised template (eq. 15, docs/paper-reading.md §5). Keys marked (ours) differ from the
# paper's method (`experiment=paper`); docs/decisions.md gives each one's evidence.
# m: time-normalised frames per QNT (about one gait cycle at 25 fps); integer >= 2
m: 24
# normalization: resample (tracks resampled to m frames, then quantised) | shift (as resample, the nearest
# template over the m circular time shifts; ours: docs/decisions.md#normalization) | cycle (one cycle cut
# by autocorrelation, resampled to m)
normalization: shift
# translation: tracked (states of the tracked landmarks' distances from the hip; ours:
# docs/decisions.md#translation) | kinematics (by fuzzy qualitative kinematics of the orientation states, eqs. 9-15)
translation: tracked
# sides (full skeleton): tracked (the tracker's left/right labels) | canonical (per sequence, the limb that
# moves more first) | sorted (per frame, the arm and thigh raised further first; ours: docs/decisions.md#sides)
sides: sorted
# orientation_distance: circular (orientation states compared on the circle: one state's step costs 1/r,
# across the cut at 0 = 2 pi too; docs/decisions.md#orientation-distance) | linear (positions state/r on [0, 1])
orientation_distance: circular
# lost_frames: drop (the frames the tracker flagged lost; a sequence keeps all if fewer than two would
# remain; ours: docs/decisions.md#lost-frames) | keep
lost_frames: drop
# velocity: append the crisp velocity features below (ours: docs/decisions.md#velocity)
velocity: true
# angular_velocity_mode: mean (each joint's mean |omega| over the sequence, on every frame) | frame (signed
# per-frame omega, time-normalised with the states)
angular_velocity_mode: mean
# angular_velocity_scale: rad/frame mapped to the end of [0, 1] (mean: clip(|omega|/scale, 0, 1);
# frame: 0.5 + 0.5 clip(omega/scale, -1, 1)); > 0
angular_velocity_scale: 0.3
# hip_speed_scale: leg lengths/frame mapped to 1 (clip(v/scale, 0, 1)); > 0
hip_speed_scale: 0.25
# velocity_weight: multiplies the angular-velocity features in the Euclidean metric; >= 0
velocity_weight: 2.0
# arm_velocity_weight: replaces velocity_weight for the shoulders' and elbows' features; null = the same;
# >= 0 (docs/decisions.md#arm-velocity-weight)
arm_velocity_weight: 0.75
# hip_speed_weight: multiplies the hip-speed feature (repeated on all m frames); >= 0
hip_speed_weight: 4.0
# symmetry_weight: per frame, the circular distance between the two sides' orientation states of each of
# symmetry_joints, times this; 0 = none; >= 0 (ours: docs/decisions.md#symmetry)
symmetry_weight: 3.0
# symmetry_joints: a list of distinct joints of shoulder, elbow, hip, knee
symmetry_joints: [hip, knee]
# trunk_weight: multiplies the trunk's orientation states in the metric; >= 0 (ours, tuned on the real
# data: docs/decisions.md#trunk-weight)
trunk_weight: 3.0
# hip_vertical_weight: the hip's mean vertical speed, clip(mean / hip_vertical_scale, 0, 1) times this, on
# every frame (needs velocity); 0 = none; >= 0 (ours, tuned on the real data: docs/decisions.md#hip-vertical)
hip_vertical_weight: 1.5
# hip_vertical_scale: leg lengths/frame mapped to 1; > 0
hip_vertical_scale: 0.05
# arm_weight: multiplies the shoulders' and elbows' orientation states (both sides) in the metric; >= 0
# (ours: docs/decisions.md#arm-weight)
arm_weight: 0.5
# asymmetry_weight: for each of asymmetry_joints, the mean over the sequence of the angle between the two
# sides seen in the image, clip(mean / asymmetry_scale, 0, 1) times this, on every frame; 0 = none; >= 0
# (ours: docs/decisions.md#asymmetry)
asymmetry_weight: 1.0
# asymmetry_joints: a list of distinct joints of shoulder, elbow, hip, knee
asymmetry_joints: [hip, knee]
# asymmetry_scale: rad mapped to 1; > 0
asymmetry_scale: 1.0
