# GENERATED from conf/ by `python -m pipeline.config` (or `dvc exp run -S ...`).
# Do not edit by hand: change conf/ and regenerate; a test fails when this file is stale.
scenes:
  source: miniworld
  names:
  - bathroom_02
  - bathroom_03
  - bedroom_03
  - bedroom_04
  - living_room_03
  - living_room_08
  miniworld:
    seed: 0
    image_size:
    - 224
    - 224
    fov_deg: 90.0
    cam_height: 1.5
encoder:
  name: efficientnet_lite0
  batch_size: 64
  options: {}
experts:
  all_pairs_max_states: 4000
splits:
  seed: 2017
  num_eval_targets: 5
  num_starts: 100
  num_train_targets: 20
evaluation:
  seed: 0
  max_steps: 10000
