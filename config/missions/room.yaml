# The small room with the route stand-in planner: a fast end-to-end check of simulator,
# planner interface and evaluation.
name: room
description: route flight around the pillar of a small room (simulator + evaluation check)
seed: 1
drift: none
world: ../worlds/room.yaml
clock:
  mode: lockstep
  step_period_s: 0.1
  duration_s: 60.0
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
