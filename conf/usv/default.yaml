# USV steering around a pole: GAIL vs. pure RL (TRPO). Hydra group `usv`, option `default`.
# Every key here is a field of a frozen dataclass in pipeline/usv/ (documented there).
seed: 0                    # demonstrations (scripted-expert variability and starts)
seeds: [0, 1, 2, 3, 4]     # training seeds per (setup, method)
setups: [gaussian_positional, categorical_positional, gaussian_radar, categorical_radar]
methods: [gail, trpo, bc]  # bc: beyond the study, the baseline GAIL is usually compared with
env:                       # pipeline.usv.env.EnvConfig
  dt: 1.0                  # s per step
  speed: 5.0               # m/s, constant
  tau: 0.5                 # s, first-order heading response
  goal_distance: 220.0     # m from start to goal
  goal_radius: 10.0        # m, reaching it ends the episode
  collision_radius: 3.0    # m from the pole ends the episode
  bounds_radius: 250.0     # m from the pole ends the episode
  max_steps: 100           # step cap (truncation)
  start_min: 50.0          # m, start distance from the pole (training and validation)
  start_max: 100.0
  heading_noise_deg: 0.0   # training-start heading noise (validation: none)
  goal_offset: 0.0         # m, training-goal sideways shift (validation: none)
  radar_size: 32           # radar image is radar_size x radar_size pixels (>= 7)
  radar_range: 100.0       # m, image half-width and detection range
  radar_blob: 6.0          # m, width of the pole's blob
  yaw_time_constant: 0.0   # s, Nomoto T of the yaw-rate response; 0: none (the heading follows the lag above)
  max_yaw_rate_deg: 0.0    # deg/s cap on the yaw rate with yaw inertia (turning radius speed / rate); 0: none
  current: [0.0, 0.0]      # m/s, uniform drift (east, north); none by default
reward:                    # pure-RL reward, pipeline.usv.env.RewardConfig
  sigma_obstacle: 5.0
  sigma_goal: 100.0
  obstacle_weight: 2.0
  normalised: true         # G carries 1/(sigma sqrt(2 pi)) as in the study's equations 3-4; false drops it
  absorbing: true          # RL terminal values: goal 0, failure r_min / (1 - gamma) (not in the study); false: bootstrap 0
expert:                    # pipeline.usv.expert.ExpertConfig
  n_trajectories: 35
  clearance_min: 15.0
  clearance_max: 30.0
  lookahead_min: 40.0
  lookahead_max: 80.0
  gain_min: 0.4
  gain_max: 0.9
  noise_deg: 2.0
demo_gap:                  # pipeline.usv.expert.DemoGapConfig: recordings unlike the simulator (default: none)
  tau: null                # s, the recording vessel's heading lag (null: the simulator's)
  speed: null              # m/s, the recording vessel's speed (null: the simulator's)
  helm_noise_deg: null     # helm noise while recording (null: expert.noise_deg)
  radar_speckle: 0.0       # recorded radar pixels x (1 + N(0, s))
  radar_clutter: 0.0       # + |N(0, c)| sea clutter on the recorded images
  keep_failures: false     # keep failed recordings too (real recordings are not filtered)
trpo:                      # pipeline.usv.algorithms.trpo.TRPOConfig
  n_envs: 16
  n_steps: 128
  gamma: 0.99
  gae_lambda: 0.95
  max_kl: 0.01
  cg_iters: 10
  cg_damping: 0.1
  fisher_subsample: 4
  line_search_steps: 10
  line_search_shrink: 0.5
  vf_lr: 0.001
  vf_epochs: 3
  vf_batch: 256
  log_std_init: -0.5
  value_scale: 0.01
  fisher_form: auto        # auto: low-rank CG for Gaussian policies (exact, faster); generic: jvp/vjp products
gail:                      # pipeline.usv.algorithms.gail.GAILConfig
  reward_form: positive    # positive: -log(1-D); negative: log D; logit: log D - log(1-D)
  d_lr: 0.0003
  d_epochs: 1
  d_batch: 256
  absorbing: single         # single (one absorbing state, DAC) | outcome (goal and fail states) | none (bootstrap 0)
  logit_clip: 5.0
  grad_penalty: 0.0        # gradient penalty on the discriminator (mixed expert/policy inputs; 0: none)
  bc_init: 500             # behavioural-cloning updates (usv.bc) of the policy before GAIL starts (0: none, as in the study)
bc:                        # pipeline.usv.algorithms.bc.BCConfig: supervised on the same demonstrations
  batch_size: 256
  lr: 0.001
  log_every: 50
train:
  total_steps:             # environment steps per training run (bc: minibatch updates, no simulator)
    gail: 49152
    trpo: 49152
    bc: 2000
  torch_threads: 1
  curve_points: 12         # learning-curve measurements per run (validation and extended starts; 0: none)
evaluate:
  n_episodes: 15           # fixed validation starts (the study's protocol)
  expert_seed: 0
  sample_seed: 0           # sampled-action episodes on the same starts (+ the training seed)
  extended:                # more starts spread the same way: a smaller sampling error
    n_episodes: 200
    seed: 1
    heading_noise_deg: 0.0
    goal_offset: 0.0
  shifted:                 # what the simulator is not invariant to: start heading, goal offset
    n_episodes: 200
    seed: 2
    heading_noise_deg: 10.0
    goal_offset: 15.0
report:
  ci_level: 0.95           # Wilson intervals on the pooled validation episodes
ablations:                 # stage usv_ablation@<variant>: one change against these defaults at a time
  setups: [gaussian_radar, categorical_radar]   # radar IL is where our rates and the study's differ most
  seeds: [0, 1, 2]
  variants:                # method: what is trained; set: merged into this file's settings
    gail_outcome_absorbing:
      method: gail
      note: separate goal and failure absorbing states (this project's earlier default)
      set: {gail: {absorbing: outcome}}
    gail_no_absorbing:
      method: gail
      note: no absorbing state, bootstrap 0 at terminations (Ho and Ermon's GAIL)
      set: {gail: {absorbing: none}}
    gail_demo_gap:
      method: gail
      note: recordings unlike the simulator - slower helm, more helm noise, radar speckle and clutter, failures kept
      set: {demo_gap: {tau: 1.0, helm_noise_deg: 4.0, radar_speckle: 0.3, radar_clutter: 0.05, keep_failures: true}}
    trpo_unnormalised:
      method: trpo
      note: reward without 1/(sigma sqrt(2 pi)) (this project's earlier default)
      set: {reward: {normalised: false}}
    trpo_no_absorbing:
      method: trpo
      note: plain bootstrapping at terminations (no -116 failure value)
      set: {reward: {absorbing: false}}
    gail_inertia_current:
      method: gail
      note: a less agile vessel in a cross current - yaw-rate inertia T = 2 s, at most 10 deg/s (turning radius 29 m), 0.5 m/s current; demonstrations recorded under it
      set: {env: {yaw_time_constant: 2.0, max_yaw_rate_deg: 10.0, current: [0.0, 0.5]}}
    trpo_inertia_current:
      method: trpo
      note: the same vessel and current for pure RL
      set: {env: {yaw_time_constant: 2.0, max_yaw_rate_deg: 10.0, current: [0.0, 0.5]}}
    gail_from_scratch:
      method: gail
      note: the study's GAIL - the policy starts from random weights, not from 500 BC updates
      set: {gail: {bc_init: 0}}
    gail_grad_penalty:
      method: gail
      note: a gradient penalty (weight 10) on the discriminator, on top of the BC start
      set: {gail: {grad_penalty: 10.0}}
