# Beyond the study: IL 1 unit, then DAgger 1 unit (the learner's own mistakes, labelled, after BC).
phases:
  - {algorithm: il, budget: {units: 1}}
  - {algorithm: dagger, budget: {units: 1}}
