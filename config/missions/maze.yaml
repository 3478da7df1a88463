# The paper's Maze scenario. Until the exploration planner lands, `planner: route` flies the
# generator's collision-free route through every corridor, in the odometry frame.
name: maze
description: the paper's 40 x 40 x 3 m maze (route flight until the exploration planner exists)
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
  - component: planning
  - component: evaluation
components:
  planning:
    planner: route
