# Tiny rooms without rendering: synthetic views, for tests and the smoke profile.
source: grid
names: [grid_a, grid_b]
grid:
  seed: 0
  image_size: 16
  specs:
    grid_a: {width: 5, height: 4, obstacle_fraction: 0.15}
    grid_b: {width: 6, height: 5, obstacle_fraction: 0.2}
