# A tiny rendering for end-to-end tests (a few seconds): 3 subjects, 1 repetition, short clips.
# Keys as in default.yaml (see there for their meaning).
seed: 2009
subjects: 3
frames: 18
frames_jitter: 2
width: 180
height: 144
fps: 25.0
codec: FFV1
masks: true
n_jobs: 1
environments:
  A:
    activities: [walk, jog, run, bend, jack, jump, wave1, wave2]
    repetitions: 1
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
  # one KTH-like environment (docs/synthetic.md), two clips
  indoor:
    activities: [walk]
    repetitions: 1
    subjects: 2
    body_height: 60.0
    noise: 4.0
    blur: 0.5
    style: room
    ground: 0.9
    grey: true
    codec: mp4v
    body: figure
    shadow: 0.5
    shadow_direction: 70.0
    edges: 1.0
