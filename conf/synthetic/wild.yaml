# The synthetic data with what real video does in full (issue 26, docs/synthetic.md): default.yaml
# with its four KTH-like environments rendered for every subject and five activities.
# `python -m stages.compose synthetic=wild` (or `experiment=wild`, which adds the s1_wild set).
defaults:
  - default
  - _self_

environments:
  outdoor:
    activities: [walk, jog, run, wave1, wave2]
    subjects: null
  scale:
    activities: [walk, jog, run, wave1, wave2]
    subjects: null
  clothes:
    activities: [walk, jog, run, wave1, wave2]
    subjects: null
  indoor:
    activities: [walk, jog, run, wave1, wave2]
    subjects: null
