# Rendering of the embedded synthetic dataset (stage `synthesize`, fqhma/data/synthetic.py, fqhma/data/render.py).
# Every random draw derives from `seed` and the sequence's own keys (subject, activity, environment,
# repetition), so a sequence renders the same whatever else is rendered.
seed: 2009
# number of synthetic subjects s01..sNN (the same people in every environment)
subjects: 9
# wanted clip length (frames); travelling clips (walk, jog, run, jump) end earlier when the body would
# leave the frame (static camera; the whole body stays in view in every frame)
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
# subject, sensor noise (grey levels, std), optical blur (px, std), background style (wall | field)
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
