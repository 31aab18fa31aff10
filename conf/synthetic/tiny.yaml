# A tiny rendering for tests: few subjects, short clips.
seed: 2009
size: tiny
