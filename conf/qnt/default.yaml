# Qualitative normalised template (eq. 15).
# m: time-normalised frames per QNT (about one gait cycle at 25 fps); integer >= 2
m: 24
# normalization: resample (crisp tracks resampled to m frames, then quantised) | shift (as resample,
# recognition takes the minimum over circular time shifts) | cycle (one cut cycle resampled to m)
normalization: resample
# velocity: append per-frame angular velocities and the mean hip speed (speed separates walk/jog/run)
velocity: true
# angular_velocity_scale: rad/frame mapped to the ends of [0, 1] (0.5 + 0.5 clip(omega/scale, -1, 1)); > 0
angular_velocity_scale: 0.3
# hip_speed_scale: leg lengths/frame mapped to 1 (clip(v/scale, 0, 1)); > 0
hip_speed_scale: 0.25
# velocity_weight: multiplies the angular-velocity features in the Euclidean metric; >= 0
velocity_weight: 1.0
# hip_speed_weight: multiplies the hip-speed feature (repeated on all m frames); >= 0
hip_speed_weight: 1.0
