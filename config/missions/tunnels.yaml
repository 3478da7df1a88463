# The paper's Tunnels scenario, with place recognition at the central junction. Until the
# exploration planner lands, `planner: route` flies the generator's route through every tube.
name: tunnels
description: the paper's 123 x 106 x 10 m tunnel network (route flight until the exploration planner exists)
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
  - component: planning
  - component: evaluation
components:
  sensing:
    place_recognition:
      information_diag: [200.0, 200.0, 200.0, 100.0]  # the paper's tunnels loop-closure weights
      areas:
        - center: [0.0, 0.0, 0.0]
          radius_m: 7.5
          detection_probability_per_s: 0.1
