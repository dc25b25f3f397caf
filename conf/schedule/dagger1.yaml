# Beyond the study: DAgger 1 unit (BC on the states the learner visits, labelled by the expert;
# pipeline/nav/algorithms/dagger.py). A unit counts trained samples, as for IL.
phases:
  - {algorithm: dagger, budget: {units: 1}}
