# Tiny training for CI's smoke run: every schedule, one seed, seconds per stage.
defaults:
  - default
  - _self_
seeds: [0]
prefixes: [il1]                       # one prefix stage covers the mechanism (il1_drl1 continues from it)
frames_per_unit: 2000
samples_per_unit: 2000
hidden: 64
progress: false
checkpoint_every_s: 5.0
env: {max_episode_steps: 200}
drl: {num_envs_per_scene: 16}
bc: {batch_size: 128}
monitor: {points: 2, starts_per_target: 2, max_steps: 100}
dagger: {batch_size: 128, num_envs_per_scene: 8, rollout_steps: 10, updates_per_round: 4}
