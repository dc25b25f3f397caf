# Training of the navigation network (pipeline.nav); every key is documented where declared
# (pipeline/nav/schedule.py TrainConfig, a2c.py A2CConfig/RMSPropConfig, bc.py BCConfig, env.py EnvConfig).
seeds: [0, 1, 2]                      # train@<schedule>-<seed> for each
schedule_names: [drl1, il1, drl2, il2, drl1_il1, il1_drl1]   # the keys of `schedules` to train
datasets_seed: 0                      # predecessor draws of the BC "path" histories
frames_per_unit: 300000               # 1 budget unit = this many frames (DRL env steps / BC samples). Measured on 2 quiet cores (benchmarks/train_bench.py): DRL 8.4k frames/s, BC 7.7k samples/s in the six-scene setting, so the 30 units of 3 seeds train in about 19 min
hidden: 512                           # Zhu: 512
checkpoint_every_s: 60.0              # resume checkpoint at least this often
checkpoint_every_updates: 0
log_every_updates: 5
progress: true                        # tqdm bars with frames/s
env:
  goal_reward: 10.0                   # original
  step_reward: -0.01                  # original
  collision_penalty: 0.0              # original: none
  max_episode_steps: 5000             # original training cap
drl:
  num_envs_per_scene: 200             # B = 6 scenes x 200 agents stepping together
  t_max: 5                            # original
  gamma: 0.99                         # original
  entropy_beta: 0.01                  # original
  value_coef: 0.5
  lr: 7.0e-4                          # original; annealed linearly to 0 over the phase's budget
  anneal_lr: true
  clip_reward: true                   # original: rewards clipped to [-1, 1] in training
  grad_clip_norm: 40.0                # original
  rmsprop: {decay: 0.99, momentum: 0.0, epsilon: 0.1, eps_inside_sqrt: true, init_square_avg: 1.0}   # original
bc:
  batch_size: 4096                    # one scene per minibatch; large batches amortise the first layer (2.5k vs 0.47k samples/s at 1024)
  lr: 1.0e-3
  anneal_lr: true
  forms: [current, path]              # Kim's two history forms, both
  grad_clip_norm: 40.0
  optimizer: adam                     # adam | rmsprop (the DRL optimizer above)
  rmsprop: {decay: 0.99, momentum: 0.0, epsilon: 0.1, eps_inside_sqrt: true, init_square_avg: 1.0}
