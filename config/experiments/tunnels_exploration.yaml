# The paper's Tunnels at moderate drift (issue 7): 10 seeds, every component a separate process,
# lockstep. The paper: GLocal completed 80 % of its 10 runs without a collision, GBPlanner 30 %.
name: tunnels_exploration
missions:
  - ../missions/tunnels.yaml
drifts: [moderate]
seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]
metrics: [coverage_reachable_percent, coverage_percent, t50_s, t90_s, sim_s, finished, collisions,
          distance_m, realtime_factor, cpu_core_fraction.sensing,
          cpu_core_fraction.sliding_window, cpu_core_fraction.submaps,
          cpu_core_fraction.frontiers, cpu_core_fraction.planning,
          cpu_core_fraction.evaluation]
table: exploration_table
