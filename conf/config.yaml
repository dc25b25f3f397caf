# The single source of truth of the pipeline's configuration.
# params.yaml is generated from this file and its groups (`python -m pipeline.config`, or
# `dvc exp run -S group=option`/`-S key=value` through DVC's Hydra integration); never edit it.
defaults:
  - scenes: miniworld        # scene source: miniworld (default, rendered) | thor (your dumps) | grid (tiny, tests)
  - encoder: efficientnet_lite0   # efficientnet_lite0 | resnet50 (your weights) | random_cnn (tests)
  - _self_
  - optional profile: null   # `profile=smoke` shrinks every stage so the whole pipeline runs in minutes

experts:
  # Full all-pairs breadth-first search up to this many states; above it, one reverse BFS per
  # needed target (the split's training and evaluation targets), so memory is O(targets x N).
  all_pairs_max_states: 4000

splits:
  seed: 2017
  num_eval_targets: 5        # unseen targets per scene (the study: 5)
  num_starts: 100            # random start states per evaluation target (the study: 100)
  # Training targets per scene, drawn from the states that are not evaluation targets;
  # null means every such state.
  num_train_targets: 20

evaluation:
  seed: 0
  max_steps: 10000           # a trial that has not reached the target by then is a failure (the study)
