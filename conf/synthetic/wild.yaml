# The synthetic data with what real video does (issue 26, docs/synthetic.md): A and B as in
# default.yaml, plus four environments after KTH's scenarios, drawn with a body that is not the
# tracker's model. `python -m stages.compose synthetic=wild` (with `+experiment=wild` for the s1_wild set).
# Keys as in default.yaml; the camera keys (fqhma/data/synthetic.py WILD_KEYS) are described in
# docs/synthetic.md: lengths in body heights, angles in degrees, shake in px.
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
    activities: [walk, jog, run, wave1, wave2]
    repetitions: 1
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
    edges: 0.5
    contrast: 35.0
  # KTH d2: outdoors with scale change: walking towards / away from the camera, and zooming
  scale:
    <<: *outdoor
    body_height: 44.0
    ground: 0.7
    shadow_direction: 30.0
    depth_change: 1.8
    zoom: 1.6
    shake: 0.6
    edges: 0.3
  # KTH d3: outdoors with different clothes: coats, skirts, loose trousers
  clothes:
    <<: *outdoor
    body_height: 60.0
    outfit: varied
    shadow_direction: 120.0
  # KTH d4: indoors, a hard shadow on the floor, flickering light
  indoor:
    <<: *outdoor
    body_height: 70.0
    noise: 4.0
    blur: 0.5
    style: room
    ground: 0.9
    shadow: 0.5
    shadow_length: 0.9
    shadow_direction: 70.0
    shadow_softness: 0.02
    light_drift: 0.08
