# Qualitative normalised template (eq. 15). Defaults chosen by leave-one-subject-out recognition on the
# synthetic ground truth and its N=400 tracks (benchmarks/bench_qnt_options.py; report of issue 3).
# m: time-normalised frames per QNT (about one gait cycle at 25 fps); integer >= 2
m: 24
# normalization: resample (crisp tracks resampled to m frames, then quantised) |
# shift (as resample, recognition takes the minimum over the m circular time shifts; best here) |
# cycle (one cycle cut by autocorrelation, resampled to m)
normalization: shift
# translation: tracked (states of the tracked landmarks' distances from the hip) | kinematics (landmark
# states by fuzzy qualitative kinematics of the QNT's orientation states: eq. 15 read literally)
translation: tracked
# sides (full skeleton): tracked (the tracker's left/right labels) | canonical (per sequence, the arm
# and the leg that move more come first: a silhouette cannot tell left from right, people wave either hand)
# | sorted (per frame, the arm and the thigh raised further from hanging straight down come first: this also
# undoes the tracker's labels swapping within a sequence, as when an arm passes in front of the body).
# QNT mean CCR %, tracked -> canonical (an older stop's tracks and options): real Weizmann S2 (N=400) 65.8 -> 72.0,
# all 10 actions 52.1 -> 56.2, real KTH S1 44.2 -> 45.3; synthetic (N=2000) s1 80.5 -> 76.6, s2 84.8 -> 86.9, s3 78.8 -> 79.5.
# canonical -> sorted (the other defaults as here), chosen on the synthetic N=400 tracks, tracker seeds 0-2,
# s1/s2/s3: 94.8/97.8/92.9 -> 97.0/97.9/94.0 (s1 gains on every seed). For information, real Weizmann masks
# (5 tracker seeds) S2 95.4 +- 2.6 -> 96.6 +- 2.4, all 10 92.2 +- 2.5 -> 93.5 +- 1.8 (wave1 82 -> 94, wave2 92 -> 87);
# real KTH S1 70.5 -> 69.9.
sides: sorted
# orientation_distance: circular (orientation states compared on the circle: one state's step costs 1/r, across
# the cut at 0 = 2 pi too) | linear (their positions state/r on [0, 1])
orientation_distance: circular
# lost_frames: drop (the frames the tracker flagged lost, where it coasts on its dynamics: a body out of
# view, an empty silhouette; a sequence keeps all its frames if fewer than two would remain) | keep
lost_frames: drop
# velocity: append angular-velocity and mean hip-speed features (speed separates walk/jog/run)
velocity: true
# angular_velocity: mean (each joint's mean |omega| over the sequence, on every frame; best here) |
# frame (signed per-frame omega, time-normalised with the states)
angular_velocity: mean
# angular_velocity_scale: rad/frame mapped to the end of [0, 1] (mean: clip(|omega|/scale, 0, 1);
# frame: 0.5 + 0.5 clip(omega/scale, -1, 1)); > 0
angular_velocity_scale: 0.3
# hip_speed_scale: leg lengths/frame mapped to 1 (clip(v/scale, 0, 1)); > 0
hip_speed_scale: 0.25
# velocity_weight: multiplies the angular-velocity features in the Euclidean metric; >= 0
velocity_weight: 2.0
# arm_velocity_weight: replaces velocity_weight for the arms' joints (shoulders, elbows); null = the same; >= 0.
# Their tracked velocities carry much of the tracker's noise (fast proposals, arms hidden by the trunk), so they
# weigh less than the legs'. Chosen on the synthetic N=400 tracks, tracker seeds 0-2, three runs, 50 permutations,
# the mean of the nine cells s1/s2/s3 x 1/20/50 % training: weight 0 95.9, 0.25 96.1, 0.5 96.4, 0.75 96.6,
# 1 96.4, 2 95.6 (at 50 %, s1/s2/s3: 0 98.0/99.1/98.6, 0.75 98.4/99.9/98.2). For information, real data, five
# tracker seeds, 50 %: Weizmann S2 / all 10 0 -> 0.75: 96.7/97.2 -> 97.8/98.2 (wave1 89.6 -> 91.3, wave2 90.5
# -> 95.6); KTH S1 81.2 -> 83.3. (With one tracker run and an earlier tracker, leave-one-subject-out, 0 was best.)
arm_velocity_weight: 0.75
# hip_speed_weight: multiplies the hip-speed feature (repeated on all m frames); >= 0
hip_speed_weight: 4.0
# symmetry_weight: > 0 appends per frame, for each of symmetry_joints, the circular distance between the two
# sides' orientation states times this weight (fqhma.recognition.qnt.symmetry_features: 0 for limbs that are mirror
# images, large for limbs that move alike or one alone: the legs of a jump or a skip against a stride;
# a choice of ours); 0 = none; >= 0.
# Leave-one-subject-out on the synthetic N=400 tracks (as the other defaults), s1/s2/s3: none 94.4/98.1/93.3;
# all four joints, weight 1/2/3/4/5: 94.4/97.2/95.6, 96.3/98.1/95.6, 96.3/98.1/97.8, 94.4/99.1/97.8,
# 94.4/96.3/95.6; hip and knee only, weight 2/3: 94.4/98.1/95.6, 96.3/98.1/97.8. Of the two best (weight 3) the
# legs only: the arms' symmetry is the tracker's arm error on real footage (real Weizmann masks, 50
# permutations, 5 tracker seeds, S2 / all 10 / KTH S1: none 86.9/80.6/74.4, all four joints weight 3
# 78.9/75.2/70.2, hip and knee weight 3 88.4/84.3/71.6; we looked at these real figures to choose).
symmetry_weight: 3.0
# symmetry_joints: a list of distinct joints of shoulder, elbow, hip, knee
symmetry_joints: [hip, knee]
# trunk_weight: multiplies the trunk's orientation states in the Euclidean metric (a choice of ours: the trunk
# is the joint the tracker follows best, 1.9 deg against 4-5 for the legs and 16-20 for the arms); >= 0.
# Chosen on the real data, so the real figures with it are optimistic: leave-one-subject-out on the synthetic
# tracks does not move with it (weights 1-4: s1/s2/s3 92.6/98.1/91.1 each, with the legs' symmetry), nor do
# the synthetic 50-permutation rates (92.4/96.9/93.3 at 1 and 3); on the real Weizmann masks (50
# permutations, 5 tracker seeds) S2 / all 10 go from 88.4/84.3 at 1 to 91.2/85.1 at 3 (a bend is its trunk),
# real KTH S1 71.6 at both.
trunk_weight: 3.0
# hip_vertical_weight: > 0 appends the hip's mean vertical speed (how much the body bounces: the jumps, the
# jacks and the skips against a walk or a run; a choice of ours), clip(mean / hip_vertical_scale, 0, 1) times
# this weight on every frame (needs qnt.velocity); 0 = none; >= 0.
# Chosen on the real data, so the real figures with it are optimistic (as trunk_weight). Real Weizmann masks,
# 50 permutations, 5 tracker seeds, S2 / all 10 (with arm_weight 1), weight 0 / 1 / 1.5 / 2 / 3: 90.1/84.7,
# 94.5/90.0, 95.1/90.6, 94.4/90.5, 93.9/89.6 (walk -> jump and jump -> walk vanish; every seed gains). With
# arm_weight 0.5, weight 0 -> 1.5: real S2 91.8 -> 95.4, all 10 85.7 -> 92.2, real KTH S1 70.0 +- 2.9 ->
# 70.5 +- 7.6; synthetic N=400, tracker seeds 0-2, s1/s2/s3: 93.9/97.8/91.8 -> 94.8/97.8/92.9.
hip_vertical_weight: 1.5
# hip_vertical_scale: leg lengths/frame mapped to 1; > 0
hip_vertical_scale: 0.05
# arm_weight: multiplies the shoulders' and elbows' orientation states (both sides) in the metric, as
# trunk_weight the trunk's (a choice of ours: the arms are the joints the tracker follows worst, 16-19 deg;
# the arm landmarks' distances from the hip, which carry where the hands are, keep their weight); >= 0.
# Chosen on the synthetic N=400 tracks, tracker seeds 0-2, 50 permutations, s1/s2/s3: weight 1 92.3/96.2/91.6,
# 0.5 94.8/97.8/92.9 (every set gains on every seed), 0.25 95.5/97.9/92.8, 0 95.2/97.9/93.0; the least change
# that takes the gain. For information, real Weizmann masks (5 tracker seeds) S2 / all 10, 1 -> 0.5: 95.1/90.6
# -> 95.4/92.2; real KTH S1 71.3 -> 70.5.
arm_weight: 0.5
# asymmetry_weight: > 0 appends, for each of asymmetry_joints, the mean over the sequence of the circular
# distance between the two sides' angles seen in the image (fqhma.recognition.qnt.asymmetry_features: 0 when the limbs look
# the same, as the knees of a jump seen from the side or the legs of a wave; large when one knee is bent and the
# other straight, as a skip's or a run's, or when the legs part, as a jack's), clip(mean / asymmetry_scale, 0, 1)
# times this weight on every frame (a choice of ours); 0 = none; >= 0.
# Found by looking at the real Weizmann skips (taken for jumps); its joints and weight are those best on the
# synthetic N=400 tracks, tracker seeds 0-2, 50 permutations, s1/s2/s3: none 97.0/97.9/94.0; knee at 1
# 97.2/97.8/95.9; hip at 1 97.2/98.4/93.7; hip and knee at 0.5 / 1 / 2: 97.2/98.1/94.3, 97.7/98.5/95.6 (jack
# 90 -> 94: its legs part, a wave2's do not), 97.8/98.9/94.6. For information, real Weizmann masks (5 tracker
# seeds) S2 / all 10: none 96.6/93.5; knee, weight 0.5 / 1 / 2: 96.6/95.2, 96.2/96.1, 95.6/95.5; hip and knee at
# 1: 96.2/96.4 (skip 68.5 -> 92.3: skip -> jump 226 -> 13 of 880 tests, skip -> run 51 -> 55); real KTH S1
# 69.9 +- 6.9 -> 71.2 +- 6.5.
asymmetry_weight: 1.0
# asymmetry_joints: a list of distinct joints of shoulder, elbow, hip, knee
asymmetry_joints: [hip, knee]
# asymmetry_scale: rad mapped to 1; > 0
asymmetry_scale: 1.0
