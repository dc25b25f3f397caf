# A schedule: ordered phases {algorithm: drl | il (= bc) | dagger, budget: {units | frames | seconds}}.
# Placed at params key schedules.<name> by the defaults entry `- schedule@schedules.<name>: <name>`.
# DRL 2 units (the study: DRL 2 hours): the second unit continues the first from its weights, with a fresh
# optimizer as every phase has (so it continues drl1's end state, trained once per seed).
phases:
  - {algorithm: drl, budget: {units: 1}}
  - {algorithm: drl, budget: {units: 1}}
