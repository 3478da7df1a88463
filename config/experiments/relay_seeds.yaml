# The relay chain over several seeds: every run must succeed, and the sink hash must differ
# between seeds and repeat for the same seed.
name: relay_seeds
missions:
  - ../missions/relay_chain.yaml
seeds: [1, 2, 3]
set:
  - clock.duration_s=5
# A nested summary value by its dotted key.
metrics: [sim_s, cpu_core_fraction.relay_sink]
