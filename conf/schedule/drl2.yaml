# A schedule: ordered phases {algorithm: drl | il (= bc) | dagger, budget: {units | frames | seconds}}.
# Placed at params key schedules.<name> by the defaults entry `- schedule@schedules.<name>: <name>`.
# DRL 2 units (the study: DRL 2 hours).
phases:
  - {algorithm: drl, budget: {units: 2}}
