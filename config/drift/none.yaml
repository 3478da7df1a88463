# No odometry drift: the odometry pose is the true pose, bit for bit.
drift:
  level: none
  sigma_xy_mps: 0.0
  sigma_z_mps: 0.0
  sigma_yaw_radps: 0.0
  redraw_period_s: 10.0
  truncate_sigmas: 3.0
