# The platform's diagnostic graph: a seeded payload flows source -> stage -> sink through the
# lockstep barrier by zero-copy block batches. The sink's hash depends only on the seed and the
# configs, never on the process layout or machine speed. `make demo` runs this mission until
# the simulator and planners exist.
name: relay_chain
description: lockstep relay of seeded voxel block batches (platform check; no simulator yet)
seed: 1
clock:
  mode: lockstep
  step_period_s: 0.1
  duration_s: 10.0
processes:
  - component: relay_source
  - component: relay_stage
    on_exit: restart
    max_restarts: 2
  - component: relay_sink
components:
  relay_source:
    blocks_per_step: 8
  relay_stage:
    gain: 0.5
