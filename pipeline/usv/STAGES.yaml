# DVC stage definitions of the USV part (GAIL vs. pure RL); merged into dvc.yaml by the lead.
# Each stage depends on its own shell and the library modules it imports, and lists only the
# `usv.*` params it reads. The training matrix follows usv.setups x usv.methods x usv.seeds, so
# the smoke profile (usv=smoke, seeds [0]) shrinks it to 8 runs.
stages:
  usv_demos:
    cmd: python -m pipeline.stages.usv_demos
    deps:
      - pipeline/stages/usv_demos.py
      - pipeline/usv/__init__.py
      - pipeline/usv/env.py
      - pipeline/usv/expert.py
    params:
      - usv.seed
      - usv.env
      - usv.expert
    outs:
      - data/usv/demos
  usv_train:
    matrix:
      setup: ${usv.setups}
      method: ${usv.methods}
      seed: ${usv.seeds}
    cmd: >-
      python -m pipeline.stages.usv_train --setup ${item.setup} --method ${item.method}
      --seed ${item.seed}
    deps:
      - pipeline/stages/usv_train.py
      - pipeline/stages/usv_demos.py
      - pipeline/usv/__init__.py
      - pipeline/usv/env.py
      - pipeline/usv/expert.py
      - pipeline/usv/policy.py
      - pipeline/usv/trpo.py
      - pipeline/usv/gail.py
      - data/usv/demos   # read by GAIL runs only; TRPO runs list it too (one matrix)
    params:
      - usv.env
      - usv.reward
      - usv.trpo
      - usv.gail
      - usv.train
    outs:
      - models/usv/${item.setup}-${item.method}-${item.seed}
  usv_evaluate:
    cmd: python -m pipeline.stages.usv_evaluate
    deps:
      - pipeline/stages/usv_evaluate.py
      - pipeline/stages/usv_train.py
      - pipeline/usv/__init__.py
      - pipeline/usv/env.py
      - pipeline/usv/expert.py
      - pipeline/usv/policy.py
      - pipeline/usv/evaluate.py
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
  usv_report:
    cmd: python -m pipeline.stages.usv_report
    deps:
      - pipeline/stages/usv_report.py
      - pipeline/usv/report.py
      - pipeline/usv/evaluate.py
      - data/usv/evaluation.json
    params:
      - usv.report
    outs:
      - reports/usv/table.md:
          cache: false
      - reports/usv/table.csv:
          cache: false
    metrics:
      - reports/usv/metrics.json:
          cache: false
    plots:
      - reports/usv/paths.png:
          cache: false
