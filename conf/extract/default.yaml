# Foreground silhouettes (stage `extract`): `video` = background subtraction, `masks` = official masks
# (Weizmann's; the synthetic set's true silhouettes, without the cast shadow).
source: video
# Background subtraction (fqhma/data/silhouettes.py); distances are RGB grey levels (0..255), areas pixels.
low: 18.0               # hysteresis low threshold on ||frame - background||
high: 30.0              # a blob must contain at least one pixel above this
shadow_min: 0.3         # cast shadow: brightness ratio <I,B>/<B,B> in (shadow_min, shadow_max) ...
shadow_max: 0.97
shadow_chroma: 4.0      # ... and colour distortion ||I - aB|| below this
shadow_texture: 0.15    # ... and local 7x7 correlation with the background at least this, in [-1, 1) (0: off; docs/decisions.md#shadows)
shadow_texture_grey: 0.7  # the same in monochrome video (channels equal), in [-1, 1)
shadow_uniform_grey: 0.06 # monochrome: or its ratio to the background is this uniform (std over 5x5 px, >= 0; 0: off)
shadow_uniform_min: 0.7   # ... and that ratio within (min, max): a soft shadow's darkening (0..1.5)
shadow_uniform_max: 0.95
shadow_flat: 0.5        # where the background is too plain for that test: a shadow's brightness ratio is at least this, in [shadow_min, shadow_max) (0: off; docs/decisions.md#shadows)
shadow_flat_std: 2.5    # ... and the frame stays plain there: RMS detail (frame minus its 1.5 px blur, 7x7) below this, grey levels > 0
shadow_flat_noise: 1.3  # ... or below this many times the frame's median detail (its noise), >= 0 (0: off)
open_radius: 1          # morphological opening radius (px): removes isolated noise
close_radius: 2         # closing radius (px): bridges small gaps in limbs
max_hole: 50            # holes up to this area (px) are filled (not the loop of raised arms)
min_area: 80            # a largest blob smaller than this (px) is noise: empty frame
reach: 0.5              # a silhouette keeps what lies within this many body heights of its core (trunk, thighs): a limb reaches no farther, a low sun's shadow does (>= 0; 0: off; docs/decisions.md#shadows)
background_frames: 300  # at most this many evenly spaced frames enter the median background
illumination_window: 51  # px, odd: per-frame illumination gain = median filter of the brightness ratio (0: off)
# Repair of the median background when the person stays in place (jack, wave, bend), from donor
# videos of the same scene (dataset-defined) in which the person crosses the field.
repair_threshold: 60.0  # blurred median vs registered donors: a larger difference is always the person
repair_threshold_min: 12.0  # ... a smaller one never; in between repair_k x the typical residual
repair_k: 5.0
repair_copy_residual: 3.0  # typical residual up to which the person's area is copied from the donors
repair_blur: 2.5        # Gaussian sigma (px) before that comparison
repair_dilate: 5        # grow the repaired area by this radius (px) before inpainting
repair_margin: 30.0     # added to low/high inside an inpainted repaired area (its background is uncertain)
donors: 5               # at most this many donors; 0 disables the repair
donor_min_cc: 0.6       # ECC correlation a registered donor must reach to be used
donor_min_span: 0.3     # a donor's silhouette centroid travels at least this fraction of the width
# A person in place from the video alone, when no donor repaired the background: the first pass's blobs,
# as per-frame boxes, cover the person; the background is the median over the frames where a pixel is
# free, pixels free too rarely are inpainted and uncertain (repair_margin applies there).
inplace: auto           # auto: when inplace_never_free says the person stays | always | off (docs/decisions.md#shadows)
inplace_never_free: 0.1 # auto: more than this share of the covered area is free in < inplace_min_free frames, in [0, 1]
inplace_min_free: 3     # frames a pixel must be free to have a background of its own (>= 1)
inplace_min_blob: 20    # px: first-pass blobs this large make up the cover (>= 1)
inplace_grow: 4         # px the cover's boxes grow by
inplace_window: 2       # frames: a frame's cover is the union of its boxes over +- this many frames
inplace_refine: none    # grabcut: the uncertain area re-decided on each frame's own colours (cv2.grabCut) | none (docs/decisions.md#shadows)
# Decoding in a child process: an OpenCV crash (SIGABRT) becomes an error naming the file.
isolate_decoder: true
decode_timeout: 300     # seconds per video before the decoder is killed (null: no limit)
