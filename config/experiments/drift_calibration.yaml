# Drift calibration: 40 seeds x 4 drift levels of a route flight (the route stand-in planner,
# so every run flies the same path) through the maze at 1 m/s, long
# enough to pass 100 m (after about 103.5 s). 40 seeds rather than 10: the yaw error at 100 m is
# the end of a random walk (half-normal, std/mean 0.75), so a 10-seed mean scatters by about
# +-24 % around its expectation, as much as the tolerance (config/drift/README.md). The drift per 100 m is the pose error
# when the travelled distance first reaches 100 m (the paper's definition, reference §14). The
# route is flown in the drifting odometry frame, so the vehicle may graze walls: collisions are
# counted but do not end these runs.
name: drift_calibration
missions:
  - ../missions/maze.yaml
drifts: [light, moderate, strong, severe]
seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20,
        21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 37, 38, 39, 40]
set:
  - clock.duration_s=120
  - components.planning.planner=route
  - components.sensing.end_run_on_collision=false
  - components.planning.end_run_when_done=false
metrics: [drift_position_m_per_100m, drift_yaw_deg_per_100m, distance_m, collisions]
table: drift_table
reference_tolerance_percent: 25
reference:
  - {drift: light, metric: drift_position_m_per_100m, mean: 0.31, std: 0.11, source: "GLocal paper, Tab. drift"}
  - {drift: light, metric: drift_yaw_deg_per_100m, mean: 0.95, std: 0.27, source: "GLocal paper, Tab. drift"}
  - {drift: moderate, metric: drift_position_m_per_100m, mean: 0.56, std: 0.23, source: "GLocal paper, Tab. drift"}
  - {drift: moderate, metric: drift_yaw_deg_per_100m, mean: 2.10, std: 0.42, source: "GLocal paper, Tab. drift"}
  - {drift: strong, metric: drift_position_m_per_100m, mean: 1.14, std: 0.74, source: "GLocal paper, Tab. drift"}
  - {drift: strong, metric: drift_yaw_deg_per_100m, mean: 4.59, std: 1.35, source: "GLocal paper, Tab. drift"}
  - {drift: severe, metric: drift_position_m_per_100m, mean: 2.76, std: 1.39, source: "GLocal paper, Tab. drift"}
  - {drift: severe, metric: drift_yaw_deg_per_100m, mean: 8.85, std: 5.63, source: "GLocal paper, Tab. drift"}
