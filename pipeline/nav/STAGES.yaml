# Stage definitions for the lead to merge into dvc.yaml (under `stages:`).
# Needs in conf/config.yaml defaults:
#   - train: default
#   - schedule@schedules.drl1: drl1
#   - schedule@schedules.il1: il1
#   - schedule@schedules.drl2: drl2
#   - schedule@schedules.il2: il2
#   - schedule@schedules.drl1_il1: drl1_il1
#   - schedule@schedules.il1_drl1: il1_drl1
# and models/.resume/ in .gitignore (resume checkpoints of killed train runs; not outputs).
datasets:
  foreach: ${scenes.names}
  do:
    cmd: python -m pipeline.stages.datasets --scene ${item}
    deps:
      - pipeline/stages/datasets.py
      - pipeline/nav/datasets.py
      - pipeline/graph.py
      - data/scenes/${item}.h5
      - data/experts/${item}.h5
      - data/splits/${item}.json
    params:
      - train.datasets_seed
    outs:
      - data/datasets/${item}.npz
      - data/datasets/${item}.json

train:
  matrix:
    schedule: ${train.schedule_names}
    seed: ${train.seeds}
  cmd: python -m pipeline.stages.train --schedule ${item.schedule} --seed ${item.seed}
  deps:
    - pipeline/stages/train.py
    - pipeline/nav/env.py
    - pipeline/nav/model.py
    - pipeline/nav/a2c.py
    - pipeline/nav/bc.py
    - pipeline/nav/datasets.py
    - pipeline/nav/schedule.py
    - pipeline/nav/train.py
    - pipeline/nav/curves.py
    - data/scenes
    - data/splits
    - data/experts
    - data/datasets
  params:
    - scenes.names
    - schedules.${item.schedule}
    - train.frames_per_unit
    - train.hidden
    - train.env
    - train.drl
    - train.bc
    - train.log_every_updates
  outs:
    - models/${item.schedule}/seed${item.seed}/model.pt
    - models/${item.schedule}/seed${item.seed}/curves.png
  metrics:
    - models/${item.schedule}/seed${item.seed}/phases.json:
        cache: false
    - models/${item.schedule}/seed${item.seed}/dvclive/metrics.json:
        cache: false
  plots:
    - models/${item.schedule}/seed${item.seed}/dvclive/plots:
        cache: false
        x: step
