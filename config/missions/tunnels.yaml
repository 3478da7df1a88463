# The paper's Tunnels scenario, with place recognition at the central junction, explored
# autonomously with radii 0.2 m below the paper's tunnels radii (local 1.5 m, global 1.4 m, path
# following 1.3 m), because our checks are that much stricter (planning/local_planner.h), frontier
# clusters of at least 200 voxels and 25 m of backtracking (reference §13).
name: tunnels
description: the paper's 123 x 106 x 10 m tunnel network, explored autonomously
seed: 1
drift: moderate
world: ../worlds/tunnels.yaml
clock:
  mode: lockstep
  step_period_s: 0.1
  duration_s: 3600.0
processes:
  - component: sensing
  - component: sliding_window
  - component: submaps
    on_exit: restart  # resumes from its persisted submaps and pose graph
  - component: frontiers
  - component: planning
  - component: evaluation
components:
  frontiers:
    tracker: {min_cluster_voxels: 200}
    skeleton: {robot_radius_m: 1.2}
    path: {robot_radius_m: 1.2, start_radius_m: 0.8, max_start_vertices: 5, linking_max_links: 40}
  planning:
    planner: explore
    explore:
      local: {robot_radius_m: 1.3, sampling_range_m: 9.0}
      follower: {robot_radius_m: 1.1, squeeze_radius_m: 0.8}
      guard_radius_m: 0.8
      backtrack_distance_m: 25.0
  sensing:
    place_recognition:
      information_diag: [200.0, 200.0, 200.0, 100.0]  # the paper's tunnels loop-closure weights
      areas:
        - center: [0.0, 0.0, 0.0]
          radius_m: 7.5
          detection_probability_per_s: 0.1
