# The closed loop's measurement (issue 7): the maze explored autonomously, 5 seeds at no drift and
# at moderate drift, every component a separate process, lockstep. The paper: no drift finished
# in 7.58-11.0 min; moderate drift t50 2.32 min, t90 7.85 min, at 1 m/s.
name: maze_exploration
missions:
  - ../missions/maze.yaml
drifts: [none, moderate]
seeds: [1, 2, 3, 4, 5]
metrics: [coverage_reachable_percent, coverage_percent, t50_s, t90_s, sim_s, finished, collisions,
          distance_m, realtime_factor, cpu_core_fraction.sensing,
          cpu_core_fraction.sliding_window, cpu_core_fraction.submaps,
          cpu_core_fraction.frontiers, cpu_core_fraction.planning,
          cpu_core_fraction.evaluation]
table: exploration_table
