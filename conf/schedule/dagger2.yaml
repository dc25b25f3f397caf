# Beyond the study: DAgger 2 units.
phases:
  - {algorithm: dagger, budget: {units: 2}}
