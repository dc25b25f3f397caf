# A frozen, seeded random CNN: fast features for tests. Not a trained network.
name: random_cnn
batch_size: 256
options:
  dim: 64
  seed: 0
