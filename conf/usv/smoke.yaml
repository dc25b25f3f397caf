# Smoke profile (usv=smoke): the whole USV part in about a minute. Only what differs from
# default.yaml is here; everything else is composed from it.
defaults:
  - default
  - _self_

seeds: [0]
env:
  max_steps: 60
  radar_size: 16
expert:
  n_trajectories: 5
gail:
  bc_init: 20
trpo:
  n_envs: 4
  n_steps: 64
train:
  total_steps:
    gail: 512
    trpo: 512
    bc: 50
  curve_points: 2
evaluate:
  extended:
    n_episodes: 20
  shifted:
    n_episodes: 20
ablations:
  setups: [categorical_radar]
  seeds: [0]
