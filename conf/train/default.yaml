# Training of the navigation network (pipeline.nav); every key is documented where declared
# (pipeline/nav/schedule.py TrainConfig, a2c.py A2CConfig/RMSPropConfig, bc.py BCConfig, env.py EnvConfig).
# train@<schedule>-<seed> for each. Two seeds by default, the fewest that can decide a claim (one
# decides none): on 2 cores a seed's stages take about 2 hours in float32 (an AMD EPYC, 2026-12-25:
# DRL units 963-1,009 s, IL units 245-354 s, DAgger units 438-588 s at minibatches of 1,024);
# `train.seeds=[0]` for the 2-hour run, `[0,1,2,3,4]` for tighter intervals.
seeds: [0, 1]
schedule_names: ${oc.dict.keys:schedules}   # the schedules to train: every key of `schedules` (a list to train fewer)
# Schedules that begin others: each is trained once per seed (stage train_prefix), and every
# schedule whose phases begin with one continues from its end state (the longest one) instead of
# training those phases again; same results as from scratch. Each must begin a trained schedule.
prefixes: [drl1, il1, dagger1]
datasets_seed: 0                      # predecessor draws of the BC "path" histories
# One budget unit (the study: one hour of training, of DRL or of IL), chosen from measured curves
# (benchmarks/drl_sweep.md): a DRL unit is 1,400 updates of 6 scenes x 512 agents x 5 steps. On two
# sets of 5 training targets per scene, every default scene's training-target episode length was
# <= 2x the shortest path after 1,200 and after 1,300 updates (<= 1.43x and <= 1.36x at 1,200 and
# 1,400); about 6.5 min on 2 cores with bfloat16, 12.3-13.4 in float32 (Intel Xeon). An IL unit is 3M samples: with 5
# targets 98.6-98.9% BC accuracy; with every state (the default split) about 79%, 4 min here (see
# benchmarks/coverage_ladder.md). With prefixes a seed trains 3 DRL, 3 IL and 3 DAgger units.
frames_per_unit: 21504000             # DRL: environment steps per unit (1,400 updates of 15,360 frames)
samples_per_unit: 3000000             # IL: training samples per unit (null: frames_per_unit)
hidden: 512                           # Zhu: 512
matmul_dtype: bfloat16                # training matmuls on the CPU's AMX/AVX512-BF16 units (float32 weights and losses); float32 to compare
checkpoint_every_s: 60.0              # resume checkpoint at least this often
checkpoint_every_updates: 0
log_every_updates: 5
progress: true                        # tqdm bars with frames/s
monitor:                              # the network measured during training (pipeline/nav/quality.py): curves and phase ends
  points: 10                          # measurements per phase, evenly spaced in its budget, plus one before training
  starts_per_target: 10               # fixed starts per training target and per unseen evaluation target
  max_steps: 500                      # probe episode cap (the evaluation's is 10,000)
  seed: 0
  max_train_targets: 20               # training targets per scene probed (a fixed draw when there are more): probing all 627 cost minutes per point
env:
  goal_reward: 10.0                   # original
  step_reward: -0.01                  # original
  collision_penalty: 0.0              # original: none
  # original: none (the study's sparse reward, the default). 0.1 makes DRL learn its training
  # targets (ratio 41.6 -> 2.1 in 2 units) but loop on unseen ones: DRL 1 67.0 % of the unseen-target
  # trials at the 10,000 cap against 99.6 % with none (EPYC, seed 0; benchmarks/coverage_ladder.md).
  progress_reward: 0.0                # > 0 adds this times the step's decrease in steps-to-target (Habitat's DistanceToGoalReward)
  max_episode_steps: 5000             # original training cap
drl:
  # Chosen by measured time-to-quality (benchmarks/drl_sweep.md); Zhu's exact flags: train=zhu.
  num_envs_per_scene: 512             # agents per scene stepping together: more agents, more goal-reaching episodes per update (64 -> 128 -> 256 -> 512 learned ever sooner)
  envs_per_state: 0.0                 # > 0: scenes get agents in proportion to their states (measured: small scenes then lag)
  t_max: 5                            # original
  gamma: 0.99                         # original
  entropy_beta: 0.01                  # original
  value_coef: 0.25                    # Zhu's value loss 0.5 * tf.nn.l2_loss(R - V) = 0.25 * sum (R - V)^2
  lr: 1.0e-3                          # constant: 3e-3 left the policy uniform, 1e-3 learned
  anneal_lr: false
  clip_reward: true                   # original: rewards clipped to [-1, 1] in training
  bootstrap_truncation: false         # original: an episode cut at train.env.max_episode_steps is terminal; true bootstraps it from V
  loss_from_rollout: true             # the loss differentiates the acting passes instead of recomputing the rollout (same math, float rounding apart; 1.25x faster per update, benchmarks/drl_unit_bench.py); false recomputes, as the runs before 2026-12-18
  grad_clip_norm: 40.0                # original
  grad_clip: global                   # global | per_variable (the original's tf.clip_by_norm per variable)
  loss_reduction: agent_mean          # agent_mean (sum over t, mean over agents) | frame_mean
  optimizer: rmsprop                  # rmsprop (flags below) | adam (measured: learns like rmsprop, less stably)
  adam_eps: 1.0e-8
  first_layer: auto                   # tables | frames | auto (frames when an update has fewer frames than the scenes have states)
  # torch-style RMSProp: the step no longer shrinks with the gradient's scale, as the original's
  # (square average initialised to 1, eps 0.1 inside the root) does
  rmsprop: {decay: 0.99, momentum: 0.0, epsilon: 1.0e-5, eps_inside_sqrt: false, init_square_avg: 0.0}
bc:
  # One scene per minibatch. At every training state the minibatch decides, not the samples: 1024
  # against 4096, the same 3M samples (4x the steps, 2x the seconds: 11k samples/s against 22k on 2
  # AVX2 cores), IL 1 reached 93.4 / 97.9 % of the unseen-target trials against 82.9 / 91.6 %, SPL
  # 0.285 / 0.311 against 0.063 / 0.091 (seeds 0 / 1; benchmarks/bc_sweep.md)
  batch_size: 1024
  lr: 1.0e-3
  anneal_lr: true
  forms: [current, path]              # Kim's two history forms, both
  grad_clip_norm: 40.0
  optimizer: adam                     # adam | rmsprop (the DRL optimizer above)
  rmsprop: {decay: 0.99, momentum: 0.0, epsilon: 0.1, eps_inside_sqrt: true, init_square_avg: 1.0}
dagger:                               # DAgger (pipeline/nav/algorithms/dagger.py): BC's settings, plus the rounds of rollouts
  batch_size: 1024                    # as BC's; against 4096 (2026-12-25, seeds 0 / 1): DAgger 1 gains (86.3 / 91.9 % against 81.3 / 87.1 %), DAgger 2 loses (83.9 / 90.6 % against 91.3 / 96.2 %): README
  lr: 1.0e-3
  anneal_lr: true
  forms: [current, path]              # of the BC dataset that seeds the aggregate
  grad_clip_norm: 40.0
  optimizer: adam
  rmsprop: {decay: 0.99, momentum: 0.0, epsilon: 0.1, eps_inside_sqrt: true, init_square_avg: 1.0}
  num_envs_per_scene: 64              # agents rolling out per scene in a round
  rollout_steps: 40                   # steps per agent per round, each one labelled sample
  updates_per_round: 16               # minibatch steps on the aggregate between rounds
  beta0: 1.0                          # round 0 follows the expert (Ross et al.'s beta_1 = 1)
  beta_decay: 0.5                     # beta_i = beta0 * beta_decay^i
  max_episode_steps: 200              # a rollout episode restarts here
  seed_with_dataset: true             # the aggregate starts as the BC dataset
gail:                                 # GAIL (pipeline/nav/algorithms/gail.py): train.drl's actor-critic on a discriminator's reward
  lr: 1.0e-3                          # the policy's lr (agents, rollout, optimiser: train.drl)
  anneal_lr: false
  reward_form: negative               # negative: log D (<= 0; reaching the target ends the episode) | positive: -log(1 - D) | logit
  reward_scale: 0.1
  logit_clip: 5.0
  d_lr: 3.0e-4                        # the discriminator's Adam
  d_hidden: 256
  d_batch: 2048                       # rollout frames (and as many expert samples) per discriminator step
  d_updates: 1                        # discriminator steps per update
  forms: [current, path]              # the BC dataset's states are the expert's samples
