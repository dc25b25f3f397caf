# Beyond the study: DAgger 2 units: the second unit continues the first from its weights, with a fresh
# optimizer as every phase has (so it continues dagger1's end state, trained once per seed).
phases:
  - {algorithm: dagger, budget: {units: 1}}
  - {algorithm: dagger, budget: {units: 1}}
