# A schedule: ordered phases {algorithm: drl | il (= bc) | dagger, budget: {units | frames | seconds}}.
# Placed at params key schedules.<name> by the defaults entry `- schedule@schedules.<name>: <name>`.
# DRL 1 unit, then IL 1 unit on the same network (the study: DRL 1 hour + IL 1 hour).
phases:
  - {algorithm: drl, budget: {units: 1}}
  - {algorithm: il, budget: {units: 1}}
