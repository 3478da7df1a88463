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
    # The task box (the paper's ROI) in the odometry frame, which starts at the maze's centre,
    # without the voxel layers that straddle the floor (z = -1.5) and the ceiling (z = 1.5):
    # unknown voxels there border no unexplored space (a corridor's opening spans its height),
    # and clusters of them that grazing rays left ended runs as "no reachable frontier left".
    tracker: {bounds_min_m: [-20.0, -20.0, -1.4], bounds_max_m: [20.0, 20.0, 1.4]}
  planning:
    planner: explore
