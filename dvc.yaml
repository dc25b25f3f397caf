# The pipeline. Every parameter comes from params.yaml, which is generated from conf/.
# Each stage depends on its own code and only the params it reads.
stages:
  # Runs first: every stage below depends on its stamp, so a bad params.yaml stops `dvc repro`
  # here, before DVC deletes any other stage's outputs.
  check_params:
    cmd: python -m pipeline.stages.check_params
    deps:
      - pipeline/stages/check_params.py
      - pipeline/__init__.py
      - pipeline/common/cli.py
      - pipeline/common/errors.py
      - pipeline/common/io.py
      - pipeline/common/layout.py
      - pipeline/common/params.py
      - pipeline/common/progress.py
      - pipeline/common/seeding.py
      - pipeline/config.py
      - pipeline/nav/algorithms  # the registry and every algorithm it imports
      - pipeline/nav/checks.py
      - pipeline/nav/coverage.py
      - pipeline/nav/datasets.py
      - pipeline/nav/env.py
      - pipeline/nav/evaluation.py
      - pipeline/nav/metrics.py
      - pipeline/nav/model.py
      - pipeline/nav/optim.py
      - pipeline/nav/plan.py
      - pipeline/nav/quality.py
      - pipeline/nav/schedule.py
      - pipeline/nav/splits.py
      - pipeline/nav/unseen_scene.py
      - pipeline/scenes/checks.py
      - pipeline/scenes/contract.py
      - pipeline/scenes/encoders.py
      - pipeline/scenes/graph.py
      - pipeline/scenes/sources/grid.py
      - pipeline/scenes/sources/miniworld.py
      - pipeline/scenes/sources/registry.py
      - pipeline/usv/__init__.py
      - pipeline/usv/algorithms/bc.py
      - pipeline/usv/algorithms/fisher.py
      - pipeline/usv/algorithms/gail.py
      - pipeline/usv/algorithms/registry.py
      - pipeline/usv/algorithms/trpo.py
      - pipeline/usv/checks.py
      - pipeline/usv/env.py
      - pipeline/usv/evaluate.py
      - pipeline/usv/expert.py
      - pipeline/usv/policy.py
      - pipeline/usv/variants.py
    params:
      - params.yaml:
    outs:
      - data/params_checked:
          cache: false

  scenes:
    foreach: ${scenes.names}
    do:
      cmd: python -m pipeline.stages.scenes --scene ${item}
      deps:
        - pipeline/stages/scenes.py
        - pipeline/common/cli.py
        - pipeline/common/errors.py
        - pipeline/common/io.py
        - pipeline/common/layout.py
        - pipeline/common/params.py
        - pipeline/common/progress.py
        - pipeline/common/seeding.py
        - pipeline/scenes/contract.py
        - pipeline/scenes/encoders.py
        - pipeline/scenes/graph.py
        - pipeline/scenes/sources/grid.py
        - pipeline/scenes/sources/miniworld.py
        - pipeline/scenes/sources/registry.py
        - data/params_checked
        - data/${scenes.source}
      params:
        - scenes.source
        - scenes.${scenes.source}
        - encoder
      outs:
        - data/scenes/${item}.h5
      # the build's wall time: a metric, not a plain `cache: false` out, so that the stage keeps a
      # run-cache entry (a launcher job's worktree, or a return to earlier settings, restores the
      # scene instead of rendering it again)
      metrics:
        - data/scene_builds/${item}.json:
            cache: false

  splits:
    matrix:
      scene: ${scenes.names}
      seed: ${train.seeds}
    cmd: python -m pipeline.stages.splits --scene ${item.scene} --seed ${item.seed}
    deps:
      - pipeline/stages/splits.py
      - pipeline/common/cli.py
      - pipeline/common/errors.py
      - pipeline/common/io.py
      - pipeline/common/layout.py
      - pipeline/common/params.py
      - pipeline/common/seeding.py
      - pipeline/nav/splits.py
      - pipeline/scenes/contract.py
      - pipeline/scenes/graph.py
      - pipeline/scenes/lookalikes.py
      - data/params_checked
      - data/scenes/${item.scene}.h5
    params:
      - splits
    outs:
      - data/splits/seed${item.seed}/${item.scene}.json

  experts:
    foreach: ${scenes.names}
    do:
      cmd: python -m pipeline.stages.experts --scene ${item}
      deps:
        - pipeline/stages/experts.py
        - pipeline/common/cli.py
        - pipeline/common/errors.py
        - pipeline/common/io.py
        - pipeline/common/layout.py
        - pipeline/common/params.py
        - pipeline/scenes/contract.py
        - pipeline/scenes/experts.py
        - pipeline/scenes/graph.py
        - data/params_checked
        - data/scenes/${item}.h5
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
        - pipeline/common/cli.py
        - pipeline/common/errors.py
        - pipeline/common/io.py
        - pipeline/common/layout.py
        - pipeline/common/params.py
        - pipeline/common/progress.py
        - pipeline/common/seeding.py
        - pipeline/scenes/contract.py
        - pipeline/scenes/graph.py
        - pipeline/scenes/look.py
        - pipeline/scenes/lookalikes.py
        - pipeline/scenes/sources/miniworld.py
        - data/params_checked
        - data/scenes/${item}.h5
      outs:
        - reports/scenes/${item}

  datasets:
    matrix:
      scene: ${scenes.names}
      seed: ${train.seeds}
    cmd: python -m pipeline.stages.datasets --scene ${item.scene} --seed ${item.seed}
    deps:
      - pipeline/stages/datasets.py
      - pipeline/common/cli.py
      - pipeline/common/errors.py
      - pipeline/common/io.py
      - pipeline/common/layout.py
      - pipeline/common/params.py
      - pipeline/common/seeding.py
      - pipeline/nav/datasets.py
      - pipeline/scenes/contract.py
      - pipeline/scenes/graph.py
      - data/params_checked
      - data/scenes/${item.scene}.h5
      - data/experts/${item.scene}.h5
      - data/splits/seed${item.seed}/${item.scene}.json
    params:
      - train.datasets_seed
    outs:
      - data/datasets/seed${item.seed}/${item.scene}.npz
      - data/datasets/seed${item.seed}/${item.scene}.json

  # The end state of each schedule in train.prefixes (a schedule that begins others): the train
  # stages continue from it instead of training the shared phases again (pipeline/stages/train.py).
  # Stages and params come from train_plan (pipeline/nav/plan.py): each stage's only params are
  # the settings its schedule's training reads, so a DRL-only change reruns no IL or DAgger stage.
  train_prefix:
    foreach: ${train_plan.prefix}
    do:
      cmd: python -m pipeline.stages.train --schedule ${item.schedule} --seed ${item.seed} --prefix-stage
      deps:
        - pipeline/stages/train.py
        - pipeline/common/cli.py
        - pipeline/common/errors.py
        - pipeline/common/imports.py
        - pipeline/common/io.py
        - pipeline/common/layout.py
        - pipeline/common/params.py
        - pipeline/common/progress.py
        - pipeline/common/seeding.py
        - pipeline/nav/algorithms  # the registry and every algorithm it imports
        - pipeline/nav/curves.py
        - pipeline/nav/datasets.py
        - pipeline/nav/env.py
        - pipeline/nav/evaluation.py
        - pipeline/nav/inputs.py
        - pipeline/nav/model.py
        - pipeline/nav/optim.py
        - pipeline/nav/plan.py
        - pipeline/nav/quality.py
        - pipeline/nav/schedule.py
        - pipeline/nav/splits.py
        - pipeline/nav/train.py
        - pipeline/scenes/contract.py
        - pipeline/scenes/experts.py
        - pipeline/scenes/graph.py
        - data/params_checked
        - data/scenes
        - data/splits/seed${item.seed}
        - data/experts
        - data/datasets/seed${item.seed}
      params:
        - train_plan.settings.${item.schedule}
      outs:
        - models/nav/.end/seed${item.seed}/${item.schedule}.pt

  train:
    foreach: ${train_plan.train}
    do:
      cmd: python -m pipeline.stages.train --schedule ${item.schedule} --seed ${item.seed} --continue-prefix
      deps:
        - pipeline/stages/train.py
        - pipeline/common/cli.py
        - pipeline/common/errors.py
        - pipeline/common/imports.py
        - pipeline/common/io.py
        - pipeline/common/layout.py
        - pipeline/common/params.py
        - pipeline/common/progress.py
        - pipeline/common/seeding.py
        - pipeline/nav/algorithms  # the registry and every algorithm it imports
        - pipeline/nav/curves.py
        - pipeline/nav/datasets.py
        - pipeline/nav/env.py
        - pipeline/nav/evaluation.py
        - pipeline/nav/inputs.py
        - pipeline/nav/model.py
        - pipeline/nav/optim.py
        - pipeline/nav/plan.py
        - pipeline/nav/quality.py
        - pipeline/nav/schedule.py
        - pipeline/nav/splits.py
        - pipeline/nav/train.py
        - pipeline/scenes/contract.py
        - pipeline/scenes/experts.py
        - pipeline/scenes/graph.py
        - data/params_checked
        - data/scenes
        - data/splits/seed${item.seed}
        - data/experts
        - data/datasets/seed${item.seed}
        # the end state it continues (the parameter stamp when it trains from scratch)
        - ${item.start_file}
      params:
        - train_plan.settings.${item.schedule}
      outs:
        - models/nav/${item.schedule}/seed${item.seed}/model.pt
        - models/nav/${item.schedule}/seed${item.seed}/curves.png
      # phases.json and quality.json are declared as metrics, not plain `cache: false` outs: DVC
      # saves no run-cache entry for a stage with a plain uncached out, so a sweep that returned
      # to an earlier configuration would retrain instead of restoring.
      metrics:
        - models/nav/${item.schedule}/seed${item.seed}/phases.json:
            cache: false
        - models/nav/${item.schedule}/seed${item.seed}/quality.json:
            cache: false
        - models/nav/${item.schedule}/seed${item.seed}/dvclive/metrics.json:
            cache: false
      plots:
        - models/nav/${item.schedule}/seed${item.seed}/dvclive/plots:
            cache: false
            x: step

  evaluate:
    matrix:
      schedule: ${train.schedule_names}
      seed: ${train.seeds}
    cmd: python -m pipeline.stages.evaluate --schedule ${item.schedule} --seed ${item.seed}
    deps:
      - pipeline/stages/evaluate.py
      - pipeline/common/cli.py
      - pipeline/common/errors.py
      - pipeline/common/io.py
      - pipeline/common/layout.py
      - pipeline/common/params.py
      - pipeline/common/progress.py
      - pipeline/common/seeding.py
      - pipeline/nav/evaluation.py
      - pipeline/nav/model.py
      - pipeline/nav/splits.py
      - pipeline/scenes/contract.py
      - pipeline/scenes/graph.py
      - data/params_checked
      - models/nav/${item.schedule}/seed${item.seed}/model.pt
      - data/scenes
      - data/splits/seed${item.seed}
    params:
      - scenes.names
      - evaluation
    outs:
      - evaluations/${item.schedule}/seed${item.seed}

  evaluate_reference:
    matrix:
      policy: [random, oracle]
      seed: ${train.seeds}
    cmd: python -m pipeline.stages.evaluate --schedule ${item.policy} --seed ${item.seed}
    deps:
      - pipeline/stages/evaluate.py
      - pipeline/common/cli.py
      - pipeline/common/errors.py
      - pipeline/common/io.py
      - pipeline/common/layout.py
      - pipeline/common/params.py
      - pipeline/common/progress.py
      - pipeline/common/seeding.py
      - pipeline/nav/evaluation.py
      - pipeline/nav/model.py
      - pipeline/nav/splits.py
      - pipeline/scenes/contract.py
      - pipeline/scenes/graph.py
      - data/params_checked
      - data/scenes
      - data/splits/seed${item.seed}
    params:
      - scenes.names
      - evaluation
    outs:
      - evaluations/${item.policy}/seed${item.seed}

  generalise:
    foreach: ${train.seeds}
    do:
      cmd: python -m pipeline.stages.generalise --seed ${item}
      deps:
        - pipeline/stages/generalise.py
        - pipeline/common/cli.py
        - pipeline/common/errors.py
        - pipeline/common/io.py
        - pipeline/common/layout.py
        - pipeline/common/params.py
        - pipeline/common/seeding.py
        - pipeline/nav/env.py
        - pipeline/nav/evaluation.py
        - pipeline/nav/generalisation.py
        - pipeline/nav/model.py
        - pipeline/nav/splits.py
        - pipeline/scenes/contract.py
        - pipeline/scenes/graph.py
        - data/params_checked
        - models/nav/${generalisation.schedule}/seed${item}/model.pt
        - data/scenes
        - data/splits/seed${item}
      params:
        - scenes.names
        - generalisation
        - train.env
      outs:
        - evaluations/generalisation/seed${item}

  # The coverage ladder (opt-in: coverage.seeds, [] by default, defines no stage): one schedule
  # trained at one rung of training targets per scene and scored on the seed's unseen targets.
  coverage:
    matrix:
      seed: ${coverage.seeds}
      rung: ${coverage.rungs}
      schedule: ${coverage.schedules}
    cmd: python -m pipeline.stages.coverage --seed ${item.seed} --rung ${item.rung} --schedule ${item.schedule}
    deps:
      - pipeline/stages/coverage.py
      - pipeline/common/cli.py
      - pipeline/common/errors.py
      - pipeline/common/imports.py
      - pipeline/common/io.py
      - pipeline/common/layout.py
      - pipeline/common/params.py
      - pipeline/common/progress.py
      - pipeline/common/seeding.py
      - pipeline/nav/algorithms  # the registry and every algorithm it imports
      - pipeline/nav/coverage.py
      - pipeline/nav/datasets.py
      - pipeline/nav/env.py
      - pipeline/nav/evaluation.py
      - pipeline/nav/inputs.py
      - pipeline/nav/model.py
      - pipeline/nav/optim.py
      - pipeline/nav/plan.py
      - pipeline/nav/quality.py
      - pipeline/nav/schedule.py
      - pipeline/nav/splits.py
      - pipeline/nav/train.py
      - pipeline/scenes/contract.py
      - pipeline/scenes/experts.py
      - pipeline/scenes/graph.py
      - data/params_checked
      - data/scenes
      - data/splits/seed${item.seed}
      - data/experts
    # not `coverage`: a stage's results depend on its own rung and schedule only, so listing
    # another seed, rung or schedule reruns nothing (check_params validates the section)
    params:
      - scenes.names
      - schedules.${item.schedule}
      - evaluation
      - train.datasets_seed
      - train.frames_per_unit
      - train.samples_per_unit
      - train.hidden
      - train.matmul_dtype
      - train.monitor.seed
      - train.env
      - train.drl
      - train.bc
      - train.dagger
      - train.gail
      - train.log_every_updates
    outs:
      - data/coverage/seed${item.seed}/T${item.rung}/${item.schedule}

  # The ladder's table and figure: reports/coverage/seed<seed>/
  coverage_report:
    foreach: ${coverage.seeds}
    do:
      cmd: python -m pipeline.stages.coverage_report --seed ${item}
      deps:
        - pipeline/stages/coverage_report.py
        - pipeline/common/cli.py
        - pipeline/common/errors.py
        - pipeline/common/io.py
        - pipeline/common/layout.py
        - pipeline/common/params.py
        - pipeline/common/seeding.py
        - pipeline/nav/coverage.py
        - pipeline/nav/ladder.py
        - pipeline/nav/metrics.py
        - pipeline/nav/splits.py
        - pipeline/scenes/graph.py
        - data/params_checked
        - data/coverage/seed${item}
        - evaluations/random/seed${item}
      params:
        - coverage.rungs
        - coverage.schedules
        - coverage.short_cap
        - evaluation.max_steps
      outs:
        - reports/coverage/seed${item}:
            cache: false

  # The unseen-scene test: train on every scene but unseen_scene.scene, run on that one.
  unseen_scene:
    foreach: ${train.seeds}
    do:
      cmd: python -m pipeline.stages.unseen_scene --seed ${item}
      deps:
        - pipeline/stages/unseen_scene.py
        - pipeline/common/cli.py
        - pipeline/common/errors.py
        - pipeline/common/imports.py
        - pipeline/common/io.py
        - pipeline/common/layout.py
        - pipeline/common/params.py
        - pipeline/common/progress.py
        - pipeline/common/seeding.py
        - pipeline/nav/algorithms  # the registry and every algorithm it imports
        - pipeline/nav/datasets.py
        - pipeline/nav/env.py
        - pipeline/nav/evaluation.py
        - pipeline/nav/inputs.py
        - pipeline/nav/model.py
        - pipeline/nav/optim.py
        - pipeline/nav/plan.py
        - pipeline/nav/quality.py
        - pipeline/nav/schedule.py
        - pipeline/nav/splits.py
        - pipeline/nav/train.py
        - pipeline/nav/unseen_scene.py
        - pipeline/scenes/contract.py
        - pipeline/scenes/experts.py
        - pipeline/scenes/graph.py
        - data/params_checked
        - data/scenes
        - data/splits/seed${item}
        - data/experts
        - data/datasets/seed${item}
      params:
        - scenes.names
        - unseen_scene
        - schedules.${unseen_scene.schedule}
        - train.frames_per_unit
        - train.samples_per_unit
        - train.hidden
        - train.matmul_dtype
        - train.env
        - train.drl
        - train.bc
        - train.dagger
        - train.gail
        - train.log_every_updates
      outs:
        - evaluations/unseen_scene/seed${item}

  # The unseen-scene test's table: reports/unseen_scene.md
  unseen_scene_report:
    cmd: python -m pipeline.stages.unseen_scene_report
    deps:
      - pipeline/stages/unseen_scene_report.py
      - pipeline/common/cli.py
      - pipeline/common/errors.py
      - pipeline/common/io.py
      - pipeline/common/layout.py
      - pipeline/common/params.py
      - pipeline/common/seeding.py
      - pipeline/nav/evaluation.py
      - pipeline/nav/model.py
      - pipeline/nav/splits.py
      - pipeline/nav/unseen_scene.py
      - pipeline/scenes/contract.py
      - pipeline/scenes/graph.py
      - data/params_checked
      - evaluations/unseen_scene
    params:
      - scenes.names
      - schedules.${unseen_scene.schedule}
      - train.seeds
      - unseen_scene
    outs:
      - reports/unseen_scene.md:
          cache: false

  report:
    cmd: python -m pipeline.stages.report
    deps:
      - pipeline/stages/report.py
      - pipeline/common/cli.py
      - pipeline/common/errors.py
      - pipeline/common/io.py
      - pipeline/common/layout.py
      - pipeline/common/params.py
      - pipeline/common/seeding.py
      - pipeline/nav/algorithms  # the registry and every algorithm it imports
      - pipeline/nav/datasets.py
      - pipeline/nav/env.py
      - pipeline/nav/evaluation.py
      - pipeline/nav/figures.py
      - pipeline/nav/generalisation.py
      - pipeline/nav/metrics.py
      - pipeline/nav/model.py
      - pipeline/nav/optim.py
      - pipeline/nav/records.py
      - pipeline/nav/report.py
      - pipeline/nav/splits.py
      - pipeline/nav/unseen_scene.py
      - pipeline/scenes/contract.py
      - pipeline/scenes/graph.py
      - pipeline/scenes/lookalikes.py
      - data/params_checked
      - evaluations
      - models/nav    # phases.json and quality.json of every train stage (the training section and curves)
      - data/scenes
      - data/scene_builds
      - data/splits   # training and evaluation targets, for the novelty of each unseen target
    params:
      - scenes.names
      - schedules
      - train.seeds
      - train.schedule_names
      - train.frames_per_unit
      - train.samples_per_unit
      - train.monitor.max_steps
      - train.env
      - splits
      - evaluation
      - generalisation
      - unseen_scene
      - report
    outs:
      - reports/table1.csv:
          cache: false
      - reports/table1.md:
          cache: false
      - reports/table1_other_reading.csv:
          cache: false
      - reports/figure4.csv:
          cache: false
      - reports/absolute.md:
          cache: false
      - reports/generalisation.csv:
          cache: false
      - reports/generalisation.md:
          cache: false
      - reports/learning_curves.csv:
          cache: false
      - reports/novelty.csv:
          cache: false
      - reports/index.md:
          cache: false
    metrics:
      - reports/metrics.json:
          cache: false
    plots:
      - reports/figure4.png:
          cache: false
      - reports/generalisation.png:
          cache: false
      - reports/learning_curves.png:
          cache: false
      - reports/novelty.png:
          cache: false
      - reports/lookalikes.png:
          cache: false
      - reports/hard_targets.png:
          cache: false
      - reports/trajectories.png:
          cache: false

  # ---- the USV study (GAIL vs. pure RL, TRPO): its other stages are in usv/dvc.yaml ----
  usv_report:
    cmd: python -m pipeline.stages.usv_report
    deps:
      - pipeline/stages/usv_report.py
      - pipeline/common/cli.py
      - pipeline/common/errors.py
      - pipeline/common/io.py
      - pipeline/common/layout.py
      - pipeline/common/params.py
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
      - pipeline/usv/report.py
      - pipeline/usv/stats.py
      - data/params_checked
      - data/usv/evaluation.json
      - data/usv/ablations
    params:
      - usv.report
      - usv.ablations
      - usv.env
      - usv.expert
      - usv.train
      - usv.gail
      - usv.reward
      - usv.demo_gap
    outs:
      - reports/usv/table.md:
          cache: false
      - reports/usv/table.csv:
          cache: false
      - reports/usv/ablations.md:
          cache: false
    metrics:
      - reports/usv/metrics.json:
          cache: false
    plots:
      - reports/usv/paths.png:
          cache: false
      - reports/usv/curves.png:
          cache: false

# Charts that overlay schedules (`make plots`, `dvc plots show`, `dvc plots diff HEAD~1`). The
# per-stage dvclive plots above give one chart per run; these put the default schedules side by
# side (seed 0 for the dvclive curves; every seed for the evaluation-vs-time curves).
plots:
  - Evaluation vs training time (mean over scenes; every schedule and seed):
      template: schedules_vs_time
      x: seconds
      y:
        reports/learning_curves.csv: ratio
  - DRL policy entropy, seed 0 (ln 4 = 1.386 is uniform):
      x: step
      y:
        models/nav/drl1/seed0/dvclive/plots/metrics/drl/entropy.tsv: entropy
        models/nav/drl2/seed0/dvclive/plots/metrics/drl/entropy.tsv: entropy
        models/nav/drl1_il1/seed0/dvclive/plots/metrics/drl/entropy.tsv: entropy
        models/nav/il1_drl1/seed0/dvclive/plots/metrics/drl/entropy.tsv: entropy
  - DRL training episode length, seed 0:
      x: step
      y:
        models/nav/drl1/seed0/dvclive/plots/metrics/drl/episode_length.tsv: episode_length
        models/nav/drl2/seed0/dvclive/plots/metrics/drl/episode_length.tsv: episode_length
        models/nav/drl1_il1/seed0/dvclive/plots/metrics/drl/episode_length.tsv: episode_length
        models/nav/il1_drl1/seed0/dvclive/plots/metrics/drl/episode_length.tsv: episode_length
  - BC and DAgger batch accuracy, seed 0:
      x: step
      y:
        models/nav/il1/seed0/dvclive/plots/metrics/bc/accuracy.tsv: accuracy
        models/nav/il2/seed0/dvclive/plots/metrics/bc/accuracy.tsv: accuracy
        models/nav/drl1_il1/seed0/dvclive/plots/metrics/bc/accuracy.tsv: accuracy
        models/nav/il1_drl1/seed0/dvclive/plots/metrics/bc/accuracy.tsv: accuracy
        models/nav/dagger1/seed0/dvclive/plots/metrics/dagger/accuracy.tsv: accuracy
  - Training-target length / shortest path (monitor), seed 0, against its own step (frames or samples):
      x: step
      y:
        models/nav/drl1/seed0/dvclive/plots/metrics/quality/train_ratio.tsv: train_ratio
        models/nav/il1/seed0/dvclive/plots/metrics/quality/train_ratio.tsv: train_ratio
        models/nav/drl2/seed0/dvclive/plots/metrics/quality/train_ratio.tsv: train_ratio
        models/nav/il2/seed0/dvclive/plots/metrics/quality/train_ratio.tsv: train_ratio
        models/nav/drl1_il1/seed0/dvclive/plots/metrics/quality/train_ratio.tsv: train_ratio
        models/nav/il1_drl1/seed0/dvclive/plots/metrics/quality/train_ratio.tsv: train_ratio
        models/nav/dagger1/seed0/dvclive/plots/metrics/quality/train_ratio.tsv: train_ratio
  - Table 1 average steps:
      template: bar_horizontal
      x: mean
      y:
        reports/table1.csv: schedule
