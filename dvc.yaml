# The pipeline. Every parameter comes from params.yaml, which is generated from conf/.
# Each stage depends on its own code and only the params it reads.
stages:
  scenes:
    foreach: ${scenes.names}
    do:
      cmd: python -m pipeline.stages.scenes --scene ${item}
      deps:
        - pipeline/stages/scenes.py
        - pipeline/scenes/contract.py
        - pipeline/scenes/sources.py
        - pipeline/scenes/grid.py
        - pipeline/scenes/miniworld_source.py
        - pipeline/scenes/encoders.py
        - pipeline/graph.py
        - data/${scenes.source}
      params:
        - scenes.source
        - scenes.${scenes.source}
        - encoder
      outs:
        - data/scenes/${item}.h5

  splits:
    foreach: ${scenes.names}
    do:
      cmd: python -m pipeline.stages.splits --scene ${item}
      deps:
        - pipeline/stages/splits.py
        - pipeline/splits.py
        - data/scenes/${item}.h5
      params:
        - splits
      outs:
        - data/splits/${item}.json

  experts:
    foreach: ${scenes.names}
    do:
      cmd: python -m pipeline.stages.experts --scene ${item}
      deps:
        - pipeline/stages/experts.py
        - pipeline/experts.py
        - pipeline/graph.py
        - data/scenes/${item}.h5
        - data/splits/${item}.json
      params:
        - experts.all_pairs_max_states
      outs:
        - data/experts/${item}.h5
        - data/experts/${item}.json

  scene_look:
    foreach: ${scenes.names}
    do:
      cmd: python -m pipeline.stages.scene_look --scene ${item}
      deps:
        - pipeline/stages/scene_look.py
        - pipeline/scenes/look.py
        - data/scenes/${item}.h5
      outs:
        - reports/scenes/${item}
