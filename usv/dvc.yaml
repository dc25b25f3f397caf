# The USV study's stages (GAIL vs. pure RL, TRPO): demonstrations, training runs, evaluation and
# ablations. They live in a dvc.yaml of their own so that DVC keeps their records in a lock of
# their own (usv/dvc.lock): after every stage DVC rewrites the whole lock its stage is in, and the
# USV runs were more than half of one shared lock's bytes. The study's report (`usv_report`) stays
# in the root dvc.yaml and depends on their outputs, so a plain `dvc repro` at the root runs
# these too. Every stage runs from the repository root (`wdir: ..`): paths, commands and params
# read as in the root dvc.yaml, and `params.yaml` is the root's.
vars:
  - ../params.yaml
stages:
  usv_demos:
    wdir: ..
    cmd: python -m pipeline.stages.usv_demos
    deps:
      - pipeline/stages/usv_demos.py
      - pipeline/__init__.py
      - pipeline/common/cli.py
      - pipeline/common/errors.py
      - pipeline/common/io.py
      - pipeline/common/layout.py
      - pipeline/common/params.py
      - pipeline/common/progress.py
      - pipeline/usv/__init__.py
      - pipeline/usv/algorithms/bc.py
      - pipeline/usv/algorithms/fisher.py
      - pipeline/usv/algorithms/gail.py
      - pipeline/usv/algorithms/registry.py
      - pipeline/usv/algorithms/trpo.py
      - pipeline/usv/env.py
      - pipeline/usv/evaluate.py
      - pipeline/usv/expert.py
      - pipeline/usv/policy.py
      - pipeline/usv/train.py
      - data/params_checked
    params:
      - usv.seed
      - usv.env
      - usv.expert
      - usv.demo_gap
    outs:
      - data/usv/demos
  usv_train:
    wdir: ..
    matrix:
      setup: ${usv.setups}
      method: ${usv.methods}
      seed: ${usv.seeds}
    cmd: >-
      python -m pipeline.stages.usv_train --setup ${item.setup} --method ${item.method}
      --seed ${item.seed}
    deps:
      - pipeline/stages/usv_train.py
      - pipeline/__init__.py
      - pipeline/common/cli.py
      - pipeline/common/errors.py
      - pipeline/common/io.py
      - pipeline/common/layout.py
      - pipeline/common/params.py
      - pipeline/common/progress.py
      - pipeline/usv/__init__.py
      - pipeline/usv/algorithms/bc.py
      - pipeline/usv/algorithms/fisher.py
      - pipeline/usv/algorithms/gail.py
      - pipeline/usv/algorithms/registry.py
      - pipeline/usv/algorithms/trpo.py
      - pipeline/usv/env.py
      - pipeline/usv/evaluate.py
      - pipeline/usv/expert.py
      - pipeline/usv/policy.py
      - pipeline/usv/train.py
      - data/params_checked
      - data/usv/demos   # read by GAIL and BC runs only; TRPO runs list it too (one matrix)
    params:
      - usv.env
      - usv.reward
      - usv.trpo
      - usv.gail
      - usv.bc
      - usv.train
      - usv.evaluate.n_episodes   # the learning curve's start sets
      - usv.evaluate.extended
    outs:
      - models/usv/${item.setup}-${item.method}-${item.seed}
  usv_evaluate:
    wdir: ..
    cmd: python -m pipeline.stages.usv_evaluate
    deps:
      - pipeline/stages/usv_evaluate.py
      - pipeline/__init__.py
      - pipeline/common/cli.py
      - pipeline/common/errors.py
      - pipeline/common/io.py
      - pipeline/common/layout.py
      - pipeline/common/params.py
      - pipeline/common/progress.py
      - pipeline/usv/__init__.py
      - pipeline/usv/algorithms/bc.py
      - pipeline/usv/algorithms/fisher.py
      - pipeline/usv/algorithms/gail.py
      - pipeline/usv/algorithms/registry.py
      - pipeline/usv/algorithms/trpo.py
      - pipeline/usv/env.py
      - pipeline/usv/evaluate.py
      - pipeline/usv/expert.py
      - pipeline/usv/policy.py
      - pipeline/usv/train.py
      - data/params_checked
      - models/usv
    params:
      - usv.setups
      - usv.methods
      - usv.seeds
      - usv.env
      - usv.reward.normalised
      - usv.expert
      - usv.evaluate
      - usv.train.torch_threads
    outs:
      - data/usv/evaluation.json
  usv_ablation:
    foreach: ${usv.ablations.variants}
    do:
      wdir: ..
      cmd: python -m pipeline.stages.usv_ablation --variant ${key}
      deps:
        - pipeline/stages/usv_ablation.py
        - pipeline/__init__.py
        - pipeline/common/cli.py
        - pipeline/common/errors.py
        - pipeline/common/io.py
        - pipeline/common/layout.py
        - pipeline/common/params.py
        - pipeline/common/progress.py
        - pipeline/usv/__init__.py
        - pipeline/usv/algorithms/bc.py
        - pipeline/usv/algorithms/fisher.py
        - pipeline/usv/algorithms/gail.py
        - pipeline/usv/algorithms/registry.py
        - pipeline/usv/algorithms/trpo.py
        - pipeline/usv/env.py
        - pipeline/usv/evaluate.py
        - pipeline/usv/expert.py
        - pipeline/usv/policy.py
        - pipeline/usv/train.py
        - pipeline/usv/variants.py
        - data/params_checked
        - data/usv/demos
      params:
        - usv.seed
        - usv.env
        - usv.reward
        - usv.expert
        - usv.demo_gap
        - usv.trpo
        - usv.gail
        - usv.bc
        - usv.train
        - usv.evaluate
        - usv.ablations.setups
        - usv.ablations.seeds
        - usv.ablations.variants.${key}
      outs:
        - data/usv/ablations/${key}.json
