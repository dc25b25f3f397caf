# Zhu et al.'s original DRL settings as one flag set (`python -m pipeline.config train=zhu`, or
# `dvc exp run -S train=zhu`): the study's A3C update rule on our synchronous agents.
#   value loss   0.5 * tf.nn.l2_loss(R - V) = 0.25 * sum_t (R - V)^2   -> value_coef 0.25
#   gradients    tf.clip_by_norm(g, 40) on each variable                -> grad_clip per_variable
#   optimizer    RMSProp, square average initialised to 1, eps 0.1 inside the root, decay 0.99
#   lr           7e-4, annealed linearly to 0 over the phase
#   loss         summed over one worker's t_max = 5 steps              -> loss_reduction agent_mean
#   reward       +10 at the target, -0.01 a step, no progress term     -> env.progress_reward 0
# Measured on the default scenes, these settings leave the policy uniform within the default
# budget (see benchmarks/drl_sweep.py and the report's training section).
defaults:
  - default
  - _self_
env:
  progress_reward: 0.0
drl:
  num_envs_per_scene: 200
  value_coef: 0.25
  grad_clip: per_variable
  grad_clip_norm: 40.0
  loss_reduction: agent_mean
  optimizer: rmsprop
  lr: 7.0e-4
  anneal_lr: true
  rmsprop: {decay: 0.99, momentum: 0.0, epsilon: 0.1, eps_inside_sqrt: true, init_square_avg: 1.0}
