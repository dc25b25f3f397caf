# Beyond the studies: IL 1 unit, then GAIL 1 unit from the BC policy (the usual start for GAIL, as
# the USV half's bc_init). Not a default schedule: `python -m pipeline.config
# +schedule@schedules.il1_gail1=il1_gail1`.
phases:
  - {algorithm: il, budget: {units: 1}}
  - {algorithm: gail, budget: {units: 1}}
