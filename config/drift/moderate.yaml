# Odometry drift level 'moderate' (paper Tab. "drift"; each level doubles the previous one).
# Biases are redrawn every 10 s from Gaussians truncated at 3 sigma and integrated in the body
# frame (model: components/common/include/glocal/common/drift.h). The sigmas are the original
# code's times 1.3 (x, y, z) and 0.88 (yaw), calibrated so that the expected pose error after the
# first 100 m of a maze route flight matches the paper's table: config/drift/README.md.
drift:
  level: moderate
  sigma_xy_mps: 0.00975
  sigma_z_mps: 0.00325
  sigma_yaw_radps: 0.00154
  redraw_period_s: 10.0
  truncate_sigmas: 3.0
