# @package _global_
# Shrinks everything so the whole pipeline runs in a couple of minutes (CI's smoke test).
defaults:
  - override /scenes: grid
  - override /encoder: random_cnn
  - override /train: smoke
  - override /usv: smoke

splits:
  num_eval_targets: 2
  num_starts: 5
  num_train_targets: 6

generalisation:
  targets_per_category: 2
  starts_per_target: 3
  max_steps: 200
  short_caps: [100]
  traces_per_scene: 1

evaluation:
  max_steps: 500

unseen_scene:
  caps: [100, 500]

report:
  bootstrap: 50

coverage:                      # the ladder's stages run in the smoke test too: 2 training targets and all
  seeds: [0]
  rungs: [2, null]
  schedules: [il1]
  short_cap: 100
