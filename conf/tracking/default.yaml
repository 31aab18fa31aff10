# Condensation tracking (stage `track`; fqhma/tracking/filter.py, fqhma/tracking/likelihood.py).
particles: 400            # particles per frame (the paper's 400, 800, 2000)
seed: 0                   # root seed; each sequence's seed is derived from it and its sequence_id
runs: 3                   # tracker runs per sequence, each with its own seed (run 0: the one-run seed); every run is a template, a query's class distances are summed over its runs (QNT; the HMMs: log-likelihoods); 1 = the paper's one track
                          # (a choice of ours. Leave-one-subject-out nearest template, templates and queries of 1 -> 3 runs, synthetic tracker seeds 0-2 as the runs: s1/s2/s3 96.3/99.1/96.3 -> 98.1/100/100;
                          #  real, for information: Weizmann S2 95.5 -> 97.3, all 10 95.8 -> 98.4, KTH 73.3 -> 80.0. The pipeline, 50 permutations: synthetic seed 0 s1/s2/s3 97.3/99.0/94.2 -> 98.0/99.1/97.8;
                          #  real, tracker seeds 0-4: Weizmann S2 96.2 -> 96.7, all 10 96.4 -> 97.2, KTH 71.2 -> 81.2 (the HMM 81.6/71.9/47.1 -> 90.9/85.6/51.9); costs 3 times the tracking;
                          #  these QNT figures with qnt.arm_velocity_weight 0, before it became 0.75)
n_jobs: 2                 # sequences tracked in parallel (results identical for any value)
skeleton: full            # half (the paper's 5 DOF) | full (both arms and both legs)
noise:                    # dynamics: constant velocity + Gaussian noise (std per frame)
  translation: 1.0        # px, on tx, ty
  angle: 0.06             # rad, on the limb joints
  trunk: 0.02             # rad, on the trunk angle
  translation_velocity: 0.5  # px/frame, on the translation velocities
  angle_velocity: 0.04    # rad/frame, on the joint velocities (trunk: scaled by trunk/angle)
  wide_fraction: 0.0      # fraction of particles drawing wide_factor times wider noise (0 = one Gaussian)
  wide_factor: 4.0        # width multiplier of those particles' noise
damping: 0.8              # fraction of the joint velocities kept per frame (1 = constant velocity; translation is never damped)
likelihood:               # log p(O|x) = -beta (w_bg model_bg + w_fg fg_uncovered + w_edge edge/edge_clip + w_thin thin_uncovered)
  beta: 25.0              # sharpness (inverse temperature)
  w_bg: 1.0               # weight of the model's fraction on background
  w_fg: 1.0               # weight of the silhouette's fraction left uncovered
  w_edge: 0.5             # weight of the outline's mean distance to silhouette edges
  edge_clip: 8.0          # px, in (0, 1000]: edge distances are clipped here
  width_scale: 1.0        # drawn widths = fqhma.skeleton.segment_widths(height) * width_scale
  w_thin: 1.0             # weight of the silhouette's thin parts left uncovered (their pixels over the silhouette's): a pixel of a thin arm or shank counts 1 + w_thin/w_fg times a trunk pixel (0 = off)
  thin_radius: 0.03       # body heights: radius of the disc whose opening of the silhouette is its core; what it does not reach is thin (fqhma.tracking.likelihood.thin_parts)
  off_image: background   # model pixels off the image: background (counted as model on background: pushed into the view) | unseen (not counted: a body partly out of the frame may be drawn where it is)
                          # (opt-in: synthetic environment A walk/run/jack/bend, true masks, 400 particles, one run: knee2 4.2 -> 4.7, elbow2 13.0 -> 14.0 deg, elbow 13.4 -> 12.1, landmarks 3.30 -> 3.37 px, bodies always in view, so run-to-run noise, but past 0.3 deg)
  thin_scope: in_place    # bodies w_thin applies to: in_place (a silhouette that does not travel init.facing_travel body heights, as prior.arm_exclusion_scope) | all
                          # (an option of ours, new 2026-12-22. w_thin 0 -> 1, thin_radius 0.03, scope in_place, three runs, 50 permutations: synthetic tracker seeds 0-2, landmarks 2.954 -> 2.926 px, shoulders 16.2/17.5 -> 15.7/17.5 deg, elbows 15.9/18.6 -> 15.6/18.5, hips and knees within 0.01, trunk 1.87 -> 1.95, QNT mean of s1/s2/s3 at 1/20/50 % 96.84 -> 96.83;
                          #  real, tracker seeds 0-4: Weizmann S2 98.9 -> 99.8 (100, 98.8, 100, 100, 100), all 10 98.9 -> 99.4, KTH S1 and S3 the same tracks (every body travels).
                          #  Screened on synthetic seed 0 with scope all: w_thin 2, radius 0.04: landmarks 2.96 -> 3.41 px, QNT 96.7 -> 95.9 (arms change sides); 5: 3.85 px, 95.3; 1 with 0.03: 2.93 px, 96.3. Scope all over seeds 0-2: 2.94 px, QNT 96.5)
init:                     # automatic initialisation (unless pose is given)
  height_frames: 10       # first whole frames for the initial velocity, the start frame (start: height) and the height (height: first)
  start: height           # height: the filter starts from the one of the first height_frames whole frames whose bounding box is nearest the body's height (arms down, legs straight: an ordinary pose for the search) | first: the first whole frame
                          # (189 synthetic sequences, N=400, first -> height: hip/knee 4.6/5.2 -> 4.1/4.4 deg, shoulders 26/25 -> 21/26 deg, run's knees 8.4 -> 6.3 deg)
  height: sequence        # sequence: head top to sole over all whole frames (arms raised above the head do not count) | first: the tallest bounding box of the first height_frames frames
  height_percentile: 75.0 # sequence: percentile of the per-frame heights, in [0, 100]
  head_width: 0.11        # sequence: rows whose longest run is narrower than this x the box height (arms) are above the head, in [0, 1)
  samples: 3000           # random poses in the first search round
  rounds: 6               # refinement rounds around the best poses
  keep: 60                # poses kept between rounds
  sweeps: 3               # sweeps of shape, limb (2-D grid) and coordinate searches on the best pose
  grid: 24                # grid values per joint and sweep (a limb's two joints: grid x grid)
  spread: 0.05            # rad (x20 px for tx, ty): spread of the initial particles
  pose: null              # manual initial pose {tx, ty, height (px), <joint>: rad for every joint}
  facing: auto            # auto: the way the body travels, else as pose | pose: the pose search tries both | right | left | none: knees bend one way only (with a manual pose, auto and pose are none)
  facing_travel: 0.5      # auto: body heights the silhouette's centroid must move between the first and last whole frames to face that way; also what travels for prior.arm_exclusion_scope and likelihood.thin_scope (with a manual pose: between the first and last frames seen)
                          # (189 synthetic sequences, N=400: pose -> auto, 3 walkers and 1 jogger no longer face backwards with knees that cannot bend: walk hip/knee 6.3/8.0 -> 3.3/4.5 deg)
  facing_slack: 0.1       # rad a knee may bend the wrong way past straight
  shape: true             # search the body height and the limb and trunk width scales too
prior:                    # soft pose prior log p(x), added to log p(O|x): a joint bent past its free range pays (excess/scale)^2 nats
                          # (189 synthetic sequences, N=400, off -> on: hip 10.3 -> 7.5, knee 14.2 -> 10.5, elbow 52.5 -> 33.7 deg)
  hip: 1.05               # rad: free deviation of a thigh from hanging down (60 deg; null = no prior)
  knee: 1.9               # rad: free knee flexion (109 deg): a shank folded up behind the thigh is unlikely
  shoulder: null          # rad: free deviation of an upper arm from hanging down (null: arms go overhead)
  elbow: 2.0              # rad: free elbow flexion (115 deg)
  scale: 0.25             # rad of excess that costs one nat
  shoulder_tilt: 1.0      # nats an upper arm pays pointing straight up rather than down, (1 - cos)/2 in between: an arm hidden by the trunk hangs, any arm the silhouette shows wins (>= 0; 0 = off)
                          # (189 synthetic sequences, N=400, 0.3 -> 1.0: shoulders 18/26 -> 18/20 deg, wave1's hanging arm 63 -> 33 deg (own seeds), landmarks 3.6 -> 3.2 px, legs within 0.2 deg; 2.0 holds raised arms down: jack's shoulders 35 -> 50 deg)
  arm_exclusion: 1.0      # nats two arms raised above the shoulders pay lying one on the other (fqhma.tracking.filter.arm_overlap, 0 apart to 1 on one another): in a one-hand wave the second model arm no longer joins the waving one; the arms' widths enter, so where raised arms overlap at the start frame the shape sweep leans to thinner arms by up to this (>= 0; 0 = off, the tracker of before 2026-12-21's third stop)
                          # (an option of ours. 0 -> 1 with scope in_place, three runs, 50 permutations: synthetic tracker seeds 0-2, QNT mean of s1/s2/s3 at 1/20/50 % 96.6 -> 96.9 (seed 0's s1/s2/s3 98.9/99.9/96.6 -> 98.9/100/96.7), landmarks 3.05 -> 2.95 px, shoulders 18.0 -> 16.85 deg, elbows 16.9 -> 17.2, legs within 0.02; real, tracker seeds 0-4: Weizmann S2 97.8 -> 98.9 (100, 94.4, 100, 100, 100), all 10 98.2 -> 98.9 (wave1 91 -> 97.5 %), KTH S1 83.3 (its walks, jogs and runs travel: the same tracks). Scope all: synthetic 96.6, Weizmann all 10 98.5 (skip 95.5: taken for run), KTH 76.5 (68.4-79.9). 2: synthetic 97.0 with scope all, but landmarks 3.00 px and the legs 0.1-0.2 deg worse. Counting arms below the shoulders too: synthetic s3 96.6/98.7/99.2 -> 92.3/97.6/94.9, as arms hang together in side views)
  arm_exclusion_scope: in_place  # bodies it applies to: in_place (a silhouette that does not travel init.facing_travel body heights: bend, jack, jump in place, waves; a walk, jog, run, skip, side step or forward jump is tracked as with the term off) | all
limits: null              # joint limits override {joint: [lo, hi]} rad; null = fqhma.skeleton's
shoulder_stop: level      # where an upper arm's range stops: level (fqhma.skeleton's limits: held out level on one side, so an arm raised on that side must jump the stop) | up (pointing straight up past the head: arms come down the side they went up, either side; the arm proposals do not move an arm over the head)
                          # (a choice of ours; see fqhma.tracking.filter.SHOULDER_STOPS. level with smooth_wrap plain -> up with smooth_wrap shoulders, 189 synthetic sequences, N=400: shoulders 17.5/20.5 -> 15.8/20.5, elbows 16.3/17.6 -> 14.9/18.6 deg (bend 10 -> 7, wave2 22 -> 12-14, jack 31 -> 35-39: its arms, hanging together, part either way), legs within 0.3 deg, IoU 0.84 -> 0.85, QNT s1/s2/s3 92.4/96.9/93.3 -> 88.7/95.7/94.3 (seed 1 of the default: 89.3/95.0/89.0); real Weizmann masks, 50 permutations, 5 seeds: S2 91.2 -> 88.3, all 10 85.1 -> 85.1, IoU 0.795 -> 0.802; so not the default)
min_area: 20              # px: a smaller silhouette counts as empty (frame coasted, lost)
lost_iou: 0.2             # the best particle's IoU with the silhouette below this flags the frame lost
reinit_after: 5           # consecutive lost frames with a silhouette before the pose search reruns
scale: sequence           # sequence: one body height (init.height) | frame: the height follows the silhouette's (head top to sole, the init.height_percentile over scale_window frames of whole silhouettes), scaled from the start frame's searched shape
                          # (opt-in: synthetic environment A walk/run/jack/bend, true masks, 400 particles, one run, sequence -> frame with off_image unseen: knees 4.4/4.2 -> 5.0/5.1 deg, hips 4.1 -> 4.6, landmarks 3.30 -> 3.50 px, bend's IoU 0.89 -> 0.81 (a long bend shortens the window's height); on KTH S1 it raises the model IoU, see docs/real-video.md)
scale_window: 25          # frames (odd) of that running percentile
scale_range: 1.6          # frame: a silhouette is a whole body when upright and its height is within this factor of the sequence's (init.height) either way (d2's zoom: up to 1.4)
scale_rate: 0.02          # largest relative change of that height per frame, outwards from the start frame (a walker 5 m away nearing at 1.5 m/s: 1.2 % at 25 frames/s)
resample_threshold: 1.0   # resample when ESS < threshold * particles (1 = every frame)
estimate: map             # map (best particle: the proposals and the local search land on it) | mean (weighted particle mean)
                          # (189 synthetic sequences, N=400, mean -> map: knee 5.3 -> 5.1 deg; at N=2000 the mean dilutes the refined particle among more particles)
layers: 1                 # annealing layers per frame (1 = plain condensation; each adds a likelihood pass)
layer_noise: 0.5          # noise of annealing layer l = layer_noise^l x the dynamics' noise
partitioned: false        # partitioned sampling: torso, then each limb, noise+weight+resample in turn (1 + limbs likelihood passes per frame); false = plain condensation, one pass
refine: 4                 # rounds of local search on the best particle per frame, which then replaces the weakest one (0 = plain condensation)
refine_by: limb           # (coordinate -> limb, same data: hip 7.5 -> 5.8, knee 10.5 -> 7.5 deg, same cost) limb: each limb's two joints on a 5 x 5 grid (+-0.15 rad), tx, ty, trunk one at a time | coordinate: every coordinate alone (+-0.25 rad / +-0.04 height, 9 values)
smooth: 7                 # frames (odd): Savitzky-Golay smoothing of the estimates over past and future frames, velocities from its derivative (0 = off: the filter's estimates as they are)
smooth_order: 2           # polynomial order of that smoothing (< smooth)
smooth_wrap: shoulders    # shoulders (the shoulders unwrapped first: an arm the proposals moved across its stop is smoothed the short way, not swung round to the other side of the body) | plain (every angle smoothed as a plain number)
                          # (plain -> shoulders, 189 synthetic sequences, N=400: shoulders 17.5/20.5 -> 16.1/18.7 deg, bend's 10 -> 6.5, wave2's 22 -> 11-13, jack's 31 -> 34-35, legs unchanged, landmarks 3.23 -> 3.00 px, IoU 0.84 -> 0.85, QNT s1/s2/s3 92.4/96.9/93.3 -> 92.4/98.2/93.3;
                          #  real Weizmann masks, 50 permutations, 5 seeds, for information: S2 91.2 +- 4.0 -> 90.1 +- 2.6, all 10 85.1 -> 84.7, IoU 0.795 -> 0.799)
arm_proposals: true       # each frame, the best particle's arms are also tried on the arms the silhouette shows and the model leaves uncovered (two-link fits to each side's farthest pixels): fast waves and raised arms outrun the dynamics
                          # (189 synthetic sequences, N=400, with prior.shoulder_tilt and init.height: sequence, against neither: elbows 36/38 -> 19/20 deg, hip/knee 6.6/8.4 -> 6.2/7.2 deg; costs about 5 % of the frame rate)
leg_proposals: true       # each frame, a leg of the best particle is also tried on the foot the silhouette shows and the model leaves uncovered (two-link fits to the farthest uncovered pixels beyond the hip): a shank kicked back in a stride
root_proposals: true      # each frame, the best particle's hip is also moved on a 5 x 5 grid (+-0.02, +-0.04 body heights) with the feet held (two-link legs to the old ankles), the trunk aimed at the old shoulder and the arms keeping their directions, and its trunk turned about the hip, the arms keeping theirs: a crouch or a lean bends several joints at once
                          # (189 synthetic sequences, N=400, own seeds, arms only -> arms, legs and root: hip/knee 6.5/7.8 -> 4.8/5.9 deg, trunk 3.8 -> 2.5 deg; jump 10.6/12.1 -> 4.9/6.5 deg)
