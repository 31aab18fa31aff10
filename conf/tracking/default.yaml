# Condensation tracking (stage `track`; fqhma/tracking/filter.py, fqhma/tracking/likelihood.py).
particles: 400            # particles per frame (the paper's 400, 800, 2000)
seed: 0                   # root seed; each sequence's seed is derived from it and its sequence_id
runs: 3                   # tracker runs per sequence, each a template; a query's scores sum over its runs; 1 = the paper's (docs/decisions.md#runs)
skeleton: full            # half (the paper's 5 DOF) | full (both arms and both legs; docs/decisions.md#skeleton)
noise:                    # dynamics: constant velocity + Gaussian noise (std per frame)
  translation: 1.0        # px, on tx, ty
  angle: 0.06             # rad, on the limb joints
  trunk: 0.02             # rad, on the trunk angle
  translation_velocity: 0.5  # px/frame, on the translation velocities
  angle_velocity: 0.04    # rad/frame, on the joint velocities (trunk: scaled by trunk/angle)
  wide_fraction: 0.0      # fraction of particles drawing wide_factor times wider noise (0 = one Gaussian)
  wide_factor: 4.0        # width multiplier of those particles' noise
damping: 0.8              # fraction of the joint velocities kept per frame, in [0, 1] (1 = the paper's constant velocity; translation is never damped; docs/decisions.md#damping)
likelihood:               # log p(O|x) = -beta (w_bg model_bg + w_fg fg_uncovered + w_edge edge/edge_clip + w_thin thin_uncovered)
  beta: 25.0              # sharpness (inverse temperature)
  w_bg: 1.0               # weight of the model's fraction on background
  w_fg: 1.0               # weight of the silhouette's fraction left uncovered
  w_edge: 0.5             # weight of the outline's mean distance to silhouette edges
  edge_clip: 8.0          # px, in (0, 1000]: edge distances are clipped here
  width_scale: 1.0        # drawn widths = fqhma.skeleton.segment_widths(height) * width_scale
  w_thin: 1.0             # weight of the silhouette's thin parts left uncovered (their pixels over the silhouette's); 0 = off, the paper's (docs/decisions.md#thin-parts)
  thin_radius: 0.03       # body heights: radius of the disc whose opening of the silhouette is its core; what it does not reach is thin (fqhma.tracking.likelihood.thin_parts)
  thin_scope: in_place    # bodies w_thin applies to: in_place (a silhouette that does not travel init.facing_travel body heights) | all
  off_image: background   # model pixels off the image: background (count as model on background: the body is pushed into view) | unseen (not counted: a body partly out of the frame is drawn where it is; docs/decisions.md#off-image)
init:                     # automatic initialisation unless pose is given (the paper initialises by hand: docs/decisions.md#initialisation)
  height_frames: 10       # first whole frames for the initial velocity, the start frame (start: height) and the height (height: first)
  start: height           # height: the filter starts from the one of the first height_frames whole frames whose bounding box is nearest the body's height | first: the first whole frame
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
  facing_travel: 0.5      # auto: body heights the silhouette's centroid must move between the first and last whole frames to face that way (also what travels for the in_place scopes)
  facing_slack: 0.1       # rad a knee may bend the wrong way past straight
  shape: true             # search the body height and the limb and trunk width scales too
prior:                    # soft pose prior log p(x), added to log p(O|x): a joint bent past its free range pays (excess/scale)^2 nats (docs/decisions.md#pose-prior)
  hip: 1.05               # rad: free deviation of a thigh from hanging down (60 deg; null = no prior)
  knee: 1.9               # rad: free knee flexion (109 deg): a shank folded up behind the thigh is unlikely
  shoulder: null          # rad: free deviation of an upper arm from hanging down (null: arms go overhead)
  elbow: 2.0              # rad: free elbow flexion (115 deg)
  scale: 0.25             # rad of excess that costs one nat
  shoulder_tilt: 1.0      # nats an upper arm pays pointing straight up rather than down, (1 - cos)/2 in between; >= 0, 0 = off (docs/decisions.md#shoulder-tilt)
  arm_exclusion: 1.0      # nats two arms raised above the shoulders pay lying one on the other (fqhma.tracking.filter.arm_overlap, 0 apart to 1); >= 0, 0 = off (docs/decisions.md#arm-exclusion)
  arm_exclusion_scope: in_place  # bodies it applies to: in_place (a silhouette that does not travel init.facing_travel body heights) | all
limits: null              # joint limits override {joint: [lo, hi]} rad; null = fqhma.skeleton's
shoulder_stop: level      # where an upper arm's range stops: level (fqhma.skeleton's limits: held out level on one side) | up (pointing straight up past the head) (docs/decisions.md#shoulder-stop)
min_area: 20              # px: a smaller silhouette counts as empty (frame coasted, lost)
lost_iou: 0.2             # the best particle's IoU with the silhouette below this flags the frame lost
reinit_after: 5           # consecutive lost frames with a silhouette before the pose search reruns
scale: auto               # body height: sequence (one, init.height) | frame (follows the silhouette's head-top-to-sole height, the init.height_percentile over scale_window frames of whole bodies) | auto (frame for a body that travels and changes size by more than scale_change; docs/decisions.md#scale)
scale_window: 25          # frame: frames (odd, >= 1) of that running percentile
scale_range: 1.6          # frame: a whole body is upright and within this factor of init.height either way, > 1
scale_rate: 0.02          # frame: largest relative change of the height per frame, outwards from the start frame, in (0, 1)
scale_change: 0.10        # auto: the windowed height's largest over its smallest exceeds 1 + this, >= 0
resample_threshold: 1.0   # resample when ESS < threshold * particles (1 = every frame)
resampling: systematic    # systematic (the paper's) | stratified | residual | multinomial (docs/decisions.md#resampling)
estimate: map             # map (best particle: the proposals and the local search land on it) | mean (weighted particle mean, the paper's; docs/decisions.md#estimate)
layers: 1                 # annealing layers per frame (1 = plain condensation; each adds a likelihood pass)
layer_noise: 0.5          # noise of annealing layer l = layer_noise^l x the dynamics' noise
partitioned: false        # partitioned sampling: torso, then each limb, noise+weight+resample in turn (1 + limbs likelihood passes per frame); false = plain condensation, one pass
refine: 4                 # rounds of local search on the best particle per frame, which then replaces the weakest one; 0 = plain condensation (docs/decisions.md#refine)
refine_by: limb           # limb: each limb's two joints on a 5 x 5 grid (+-0.15 rad), tx, ty, trunk one at a time | coordinate: every coordinate alone (+-0.25 rad / +-0.04 height, 9 values)
smooth: 7                 # frames (odd): Savitzky-Golay smoothing of the estimates, velocities from its derivative; 0 = off, the paper's (docs/decisions.md#smooth)
smooth_order: 2           # polynomial order of that smoothing (< smooth)
smooth_wrap: shoulders    # shoulders (the shoulders unwrapped before smoothing: an arm moved across its stop is smoothed the short way) | plain (docs/decisions.md#smooth)
arm_proposals: true       # each frame, the best particle's arms are also tried on the arms the silhouette shows and the model leaves uncovered (docs/decisions.md#proposals)
leg_proposals: true       # each frame, a leg of the best particle is also tried on the foot the silhouette shows and the model leaves uncovered
root_proposals: true      # each frame, the best particle's hip is also moved on a 5 x 5 grid (+-0.02, +-0.04 body heights) with the feet held, and its trunk turned about the hip, the arms keeping their directions
