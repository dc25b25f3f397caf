# Beyond the studies: GAIL 1 unit (the DRL actor-critic on a discriminator's imitation reward;
# pipeline/nav/algorithms/gail.py). A unit counts environment frames, as for DRL. Not a default
# schedule: add it with `python -m pipeline.config +schedule@schedules.gail1=gail1`.
phases:
  - {algorithm: gail, budget: {units: 1}}
