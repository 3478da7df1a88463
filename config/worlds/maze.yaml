# The paper's Maze: 40 x 40 x 3 m of 2.5-4 m corridors with loops and dead ends, start at the
# centre; task box x, y in [-20, 20], z in [-1.5, 1.5] (the generator's defaults).
world:
  generator:
    type: maze
    seed: 1
