# The paper's Tunnels: a bifurcated underground network of about 123 x 106 x 10 m, tubes of
# 3-6 m diameter with height changes, junctions and dead ends, start at the centre.
world:
  generator:
    type: tunnels
    seed: 1
