# Rendering of the embedded synthetic dataset (stage `synthesize`, fqhma/data/synthetic.py, fqhma/data/render.py).
# Every random draw derives from `seed` and the sequence's own keys (subject, activity, environment,
# repetition), so a sequence renders the same whatever else is rendered.
seed: 2009
# number of synthetic subjects s01..sNN (the same people in every environment)
subjects: 9
# wanted clip length (frames); travelling clips (walk, jog, run, jump) end earlier when the body would
# leave the frame (the whole body in view in every frame, but for the clips of an environment with
# `edges`, which enter or leave)
frames: 50
# each clip's wanted length is drawn uniformly in frames +- frames_jitter
frames_jitter: 8
# frame size (px) and rate (frames/s), as Weizmann's videos
width: 180
height: 144
fps: 25.0
# AVI codec written with cv2.VideoWriter: FFV1 (lossless) or MJPG
codec: FFV1
# write the true silhouettes too (masks/<sequence_id>.npz), ground truth for `extract`
masks: true
# worker processes rendering sequences in parallel (output does not depend on it)
n_jobs: 2
# rendering environments: activities, repetitions per subject, body height (px) of a stature-1
# subject, sensor noise (grey levels, std), optical blur (px, std), background style (wall | field |
# ground | room); optional: ground (row of the feet, fraction of the height), subjects (the first n),
# codec, and what cameras do (docs/synthetic.md). A and B: the tracker's own body under a static camera;
# outdoor, scale, clothes, indoor: KTH's four scenarios with another body (a small part of them here:
# synthetic=wild renders them in full).
environments:
  A:
    activities: [walk, jog, run, bend, jack, jump, wave1, wave2]
    repetitions: 2
    body_height: 66.0
    noise: 3.0
    blur: 0.0
    style: wall
  B:
    activities: [walk, jog, run, wave1, wave2]
    repetitions: 1
    body_height: 54.0
    noise: 6.0
    blur: 0.7
    style: field
  # KTH d1: outdoors (a monochrome camera looking down on the ground), small figures (<= 40 px),
  # soft shadows, lossy video, people entering and leaving
  outdoor: &outdoor
    activities: [walk, run]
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
  # KTH d2: outdoors with scale change: walking towards / away from the camera, and zooming; a low
  # sun: a hard shadow two body heights long and thin, as in KTH's sunny d2 videos
  scale:
    <<: *outdoor
    body_height: 44.0
    ground: 0.7
    shadow: 0.55
    shadow_length: 2.0
    shadow_direction: 165.0
    shadow_softness: 0.02
    depth_change: 1.8
    zoom: 1.6
    shake: 0.6
  # KTH d3: outdoors with different clothes: coats, skirts, loose trousers
  clothes:
    <<: *outdoor
    body_height: 60.0
    outfit: varied
    shadow_direction: 120.0
  # KTH d4: indoors, a soft shadow on the wall behind, flickering light, motion blur (a long shutter)
  indoor:
    <<: *outdoor
    body_height: 70.0
    noise: 4.0
    blur: 0.5
    style: room
    ground: 0.9
    shadow: 0.55
    shadow_length: 0.9
    shadow_direction: 70.0
    shadow_softness: 0.08
    light_drift: 0.08
    exposure: 0.8     # share of the frame interval the shutter is open, in [0, 1]: a motion blur
