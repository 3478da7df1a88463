# The paper's Maze scenario: autonomous exploration (local planning in the sliding window,
# global paths to the closest reachable frontier) until no reachable frontier is left.
name: maze
description: the paper's 40 x 40 x 3 m maze, explored autonomously
seed: 1
drift: moderate
world: ../worlds/maze.yaml
clock:
  mode: lockstep
  step_period_s: 0.1
  duration_s: 1800.0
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
    # The task box (the paper's ROI) in the odometry frame, which starts at the maze's centre.
    tracker: {bounds_min_m: [-20.0, -20.0, -1.5], bounds_max_m: [20.0, 20.0, 1.5]}
  planning:
    planner: explore
