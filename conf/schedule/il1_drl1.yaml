# A schedule: ordered phases {algorithm: drl | il (= bc) | dagger, budget: {units | frames | seconds}}.
# Placed at params key schedules.<name> by the defaults entry `- schedule@schedules.<name>: <name>`.
# IL 1 unit, then DRL 1 unit; DRL trains the value head from its initial weights (the study: IL 1 hour + DRL 1 hour).
# The DRL phase steps at lr 3e-4, not train.drl.lr (1e-3, chosen for DRL from scratch): at 1e-3 it
# rewrites the imitation within 100 updates (held-out BC accuracy 86 % -> chance); at 3e-4 it keeps
# it and improves it (seeds 0 / 1: training targets 19.2 -> 6.2 and 15.4 -> 4.0 x the shortest path;
# unseen-target SPL 0.445 / 0.494 against 0.102 at 1e-3; benchmarks/drl_sweep.md). The study does
# not say its DRL phase's lr.
phases:
  - {algorithm: il, budget: {units: 1}}
  - {algorithm: drl, budget: {units: 1}, lr: 3.0e-4}
