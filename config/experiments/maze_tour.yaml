# The frontier ordering beyond the paper (issue 7): the maze at moderate drift with global paths
# to the first stop of the shortest tour through the 8 closest reachable frontiers (FUEL-like)
# instead of to the closest one. Compare with maze_exploration.yaml's moderate-drift runs.
name: maze_tour
missions:
  - ../missions/maze.yaml
drifts: [moderate]
seeds: [1, 2, 3, 4, 5]
set:
  - components.frontiers.choice.ordering=tour
metrics: [coverage_reachable_percent, t50_s, t90_s, sim_s, finished, collisions, distance_m,
          realtime_factor, cpu_core_fraction.frontiers]
table: tour_table
