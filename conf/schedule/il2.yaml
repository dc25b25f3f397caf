# A schedule: ordered phases {algorithm: drl | il (= bc) | dagger, budget: {units | frames | seconds}}.
# Placed at params key schedules.<name> by the defaults entry `- schedule@schedules.<name>: <name>`.
# IL 2 units (the study: IL 2 hours).
phases:
  - {algorithm: il, budget: {units: 2}}
