# The small room, explored autonomously: the fast end-to-end check of the whole closed loop
# (the system test runs it).
name: room
description: autonomous exploration of a small room with a pillar (closed-loop check)
seed: 1
drift: none
world: ../worlds/room.yaml
clock:
  mode: lockstep
  step_period_s: 0.1
  duration_s: 180.0
processes:
  - component: sensing
  - component: sliding_window
  - component: submaps
    on_exit: restart  # resumes from its persisted submaps and pose graph
  - component: frontiers
  - component: planning
  - component: evaluation
components:
  planning:
    planner: explore
