# The single source of truth of the pipeline's configuration.
# params.yaml is generated from this file and its groups (`python -m pipeline.config`, or
# `dvc exp run -S group=option`/`-S key=value` through DVC's Hydra integration); never edit it.
defaults:
  - scenes: miniworld        # scene source: miniworld (default, rendered) | thor (your dumps) | grid (tiny, tests)
  - encoder: efficientnet_lite0   # efficientnet_lite0 | resnet50 (your weights) | random_cnn (tests)
  - train: default           # the navigation trainers (DRL, BC) and their budgets
  # The study's six schedules; a new one is a file in conf/schedule/ and a line here, or a
  # `dvc exp run -S '+schedules.<name>.phases=[...]'` override (train.schedule_names follows the keys).
  - schedule@schedules.drl1: drl1
  - schedule@schedules.il1: il1
  - schedule@schedules.drl2: drl2
  - schedule@schedules.il2: il2
  - schedule@schedules.drl1_il1: drl1_il1
  - schedule@schedules.il1_drl1: il1_drl1
  # Beyond the study: DAgger, the standard remedy for BC's compounding errors
  - schedule@schedules.dagger1: dagger1
  - schedule@schedules.dagger2: dagger2
  - schedule@schedules.il1_dagger1: il1_dagger1
  - usv: default             # the USV study (GAIL vs. TRPO)
  - _self_
  - optional profile: null   # `profile=smoke` shrinks every stage so the whole pipeline runs in minutes

experts:
  # The expert table holds every pair of states (one table serves every seed's split); a scene
  # with more states than this is refused (the table takes about 5 x states^2 bytes).
  all_pairs_max_states: 4000

splits:
  seed: 2017                 # split k, used by training seed k of every schedule, is drawn with seed + k
  num_eval_targets: 5        # unseen targets per scene (the study: 5)
  num_starts: 100            # random start states per evaluation target (the study: 100)
  # Training targets per scene, drawn from the states that are not evaluation targets: a whole
  # number, a fraction in (0, 1) of those states (scenes differ in size), or null: every such state
  # (the default: the study builds its expert over all pairs and holds out only the 5 unseen
  # targets). Unseen-target success grows with it: IL 1 31.5 % at 5, 58 % at 20, 83-84 % at 80 or
  # all (benchmarks/coverage_ladder.md). Zhu et al.'s code trained 5 per scene: `splits.num_train_targets=5`.
  num_train_targets: null
  # A cosine (e.g. 0.999): no state whose features are that close to another state's is drawn as
  # an evaluation target (no image-goal policy can tell such a pair apart; see
  # `python -m pipeline.scenes.lookalikes`). null: every state may be drawn, as the committed run did.
  exclude_lookalikes: null

evaluation:
  seed: 0
  max_steps: 10000           # a trial that has not reached the target by then is a failure (the study)

generalisation:
  # The re-implementation study's tests of a DRL model: trained targets, targets 1 and 2 moves
  # (0.5 m, 1 m) from a trained target, other scenes (the head of one scene over another's targets).
  schedule: drl2
  seed: 0
  targets_per_category: 5
  starts_per_target: 20      # the study averages 20 episodes
  max_steps: 10000           # episodes run this long (that study's logs show 10,002-step episodes)
  short_caps: [1000]         # and are also scored at its stated cap of 1,000
  traces_per_scene: 2        # trajectories drawn on the top-down map

unseen_scene:
  # The unseen-scene test (the re-implementation study's "scenes other than the training scene", on a
  # scene the network never saw): `schedule` trains on every scene of scenes.names but `scene`, with
  # the train stage's settings, then runs on `scene`'s unseen targets with each trained scene's head
  # and with a fresh head, beside a random walk. One train stage per seed of train.seeds.
  scene: null                # null: the last of scenes.names
  schedule: il1              # IL 1 (about 4 minutes); a DRL schedule costs about 17 minutes here
  caps: [1000, 10000]        # scored at each step cap (the study's stated 1,000 and its logs' 10,000)
  seed: 0                    # the evaluation's random generator (a fresh head's init too)

coverage:
  # The coverage ladder (opt-in; pipeline/nav/coverage.py): for each seed listed, each schedule
  # trains with each rung's number of training targets per scene (a whole number, a fraction of the
  # non-evaluation states, null: every one; nested draws) and is scored on that seed's unseen
  # targets, split by the nearest training target's distance: stages coverage@<seed>-<rung>-<schedule>
  # and coverage_report@<seed> (reports/coverage/seed<seed>/). [] defines no stage. Cost: one train
  # stage per rung and schedule without prefix sharing; on 2 cores in float32 (an AMD EPYC) about
  # 3 min for an IL or DAgger rung and 17-20 for a DRL rung, e.g. `coverage.seeds=[0]`.
  seeds: []
  rungs: [5, 20, 80, null]
  schedules: [il1, dagger1, drl1]
  short_cap: 500             # success is also scored within this many steps

report:
  # 95% intervals: bootstrap (paired hierarchical: seeds, then targets within each seed and scene;
  # with the default single seed it resamples which targets were drawn, the variance that dominates
  # max, min and std over 5 targets) | t (Student-t over seeds: needs 2 or more seeds)
  interval: bootstrap
  bootstrap: 1000            # resamples for interval: bootstrap
  failures: cap              # Table 1's reading: cap (a failed trial counts at the step cap) | successes (successful trials only); the report shows both
  aggregation: geometric     # geometric (log ratios, intervals by report.interval, paired per-seed claims; the arithmetic table beside) | arithmetic (the study's: ratios to DRL 1 averaged; claims by separated intervals)

# Derived, never set: the train stages dvc.yaml generates and the settings each one reads (its
# scenes, phases and the sections of `train` its algorithms use), so that, say, a train.drl change
# reruns no IL stage. Computed from train and schedules by pipeline/nav/plan.py.
train_plan: ${nav_train_plan:}
