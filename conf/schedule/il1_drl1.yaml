# A schedule: ordered phases {algorithm: drl | il (= bc) | dagger, budget: {units | frames | seconds}}.
# Placed at params key schedules.<name> by the defaults entry `- schedule@schedules.<name>: <name>`.
# IL 1 unit, then DRL 1 unit; DRL trains the value head from its initial weights (the study: IL 1 hour + DRL 1 hour).
phases:
  - {algorithm: il, budget: {units: 1}}
  - {algorithm: drl, budget: {units: 1}}
