# conf/config.yaml with profile=smoke chosen. `python -m pipeline.config profile=smoke` points DVC's
# Hydra integration here (.dvc/config.local), so `dvc exp run -S key=value` keeps the smoke profile.
defaults:
  - config
  - override profile: smoke
  - _self_
