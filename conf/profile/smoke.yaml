# @package _global_
# Shrinks everything so the whole pipeline runs in a couple of minutes (CI's smoke test).
defaults:
  - override /scenes: grid
  - override /encoder: random_cnn

splits:
  num_eval_targets: 2
  num_starts: 5
  num_train_targets: 6
