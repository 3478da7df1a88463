# A closed 8 x 6 x 3 m room with a pillar: small and fast, for tests and quick checks.
world:
  generator:
    type: room
    seed: 1
