# GENERATED from conf/ by `python -m pipeline.config` (or `dvc exp run -S ...`).
# Do not edit by hand: change conf/ and regenerate; a test fails when this file is stale.
scenes:
  source: miniworld
  names:
  - bathroom_02
  - bathroom_03
  - bedroom_03
  - bedroom_04
  - living_room_03
  - living_room_08
  miniworld:
    seed: 0
    image_size:
    - 224
    - 224
    fov_deg: 90.0
    cam_height: 1.5
    wall_panels: true
encoder:
  name: efficientnet_lite0
  batch_size: 64
  options: {}
train:
  seeds:
  - 0
  - 1
  schedule_names:
  - drl1
  - il1
  - drl2
  - il2
  - drl1_il1
  - il1_drl1
  - dagger1
  - dagger2
  - il1_dagger1
  prefixes:
  - drl1
  - il1
  - dagger1
  datasets_seed: 0
  frames_per_unit: 21504000
  samples_per_unit: 3000000
  hidden: 512
  matmul_dtype: bfloat16
  checkpoint_every_s: 60.0
  checkpoint_every_updates: 0
  log_every_updates: 5
  progress: true
  monitor:
    points: 10
    starts_per_target: 10
    max_steps: 500
    seed: 0
    max_train_targets: 20
  env:
    goal_reward: 10.0
    step_reward: -0.01
    collision_penalty: 0.0
    progress_reward: 0.0
    max_episode_steps: 5000
  drl:
    num_envs_per_scene: 512
    envs_per_state: 0.0
    t_max: 5
    gamma: 0.99
    entropy_beta: 0.01
    value_coef: 0.25
    lr: 0.001
    anneal_lr: false
    clip_reward: true
    bootstrap_truncation: false
    loss_from_rollout: true
    grad_clip_norm: 40.0
    grad_clip: global
    loss_reduction: agent_mean
    optimizer: rmsprop
    adam_eps: 1.0e-08
    first_layer: auto
    rmsprop:
      decay: 0.99
      momentum: 0.0
      epsilon: 1.0e-05
      eps_inside_sqrt: false
      init_square_avg: 0.0
  bc:
    batch_size: 1024
    lr: 0.001
    anneal_lr: true
    forms:
    - current
    - path
    grad_clip_norm: 40.0
    optimizer: adam
    rmsprop:
      decay: 0.99
      momentum: 0.0
      epsilon: 0.1
      eps_inside_sqrt: true
      init_square_avg: 1.0
  dagger:
    batch_size: 1024
    lr: 0.001
    anneal_lr: true
    forms:
    - current
    - path
    grad_clip_norm: 40.0
    optimizer: adam
    rmsprop:
      decay: 0.99
      momentum: 0.0
      epsilon: 0.1
      eps_inside_sqrt: true
      init_square_avg: 1.0
    num_envs_per_scene: 64
    rollout_steps: 40
    updates_per_round: 16
    beta0: 1.0
    beta_decay: 0.5
    max_episode_steps: 200
    seed_with_dataset: true
  gail:
    lr: 0.001
    anneal_lr: false
    reward_form: negative
    reward_scale: 0.1
    logit_clip: 5.0
    d_lr: 0.0003
    d_hidden: 256
    d_batch: 2048
    d_updates: 1
    forms:
    - current
    - path
schedules:
  drl1:
    phases:
    - algorithm: drl
      budget:
        units: 1
  il1:
    phases:
    - algorithm: il
      budget:
        units: 1
  drl2:
    phases:
    - algorithm: drl
      budget:
        units: 1
    - algorithm: drl
      budget:
        units: 1
  il2:
    phases:
    - algorithm: il
      budget:
        units: 1
    - algorithm: il
      budget:
        units: 1
  drl1_il1:
    phases:
    - algorithm: drl
      budget:
        units: 1
    - algorithm: il
      budget:
        units: 1
  il1_drl1:
    phases:
    - algorithm: il
      budget:
        units: 1
    - algorithm: drl
      budget:
        units: 1
      lr: 0.0003
  dagger1:
    phases:
    - algorithm: dagger
      budget:
        units: 1
  dagger2:
    phases:
    - algorithm: dagger
      budget:
        units: 1
    - algorithm: dagger
      budget:
        units: 1
  il1_dagger1:
    phases:
    - algorithm: il
      budget:
        units: 1
    - algorithm: dagger
      budget:
        units: 1
usv:
  seed: 0
  seeds:
  - 0
  - 1
  - 2
  - 3
  - 4
  setups:
  - gaussian_positional
  - categorical_positional
  - gaussian_radar
  - categorical_radar
  methods:
  - gail
  - trpo
  - bc
  env:
    dt: 1.0
    speed: 5.0
    tau: 0.5
    goal_distance: 220.0
    goal_radius: 10.0
    collision_radius: 3.0
    bounds_radius: 250.0
    max_steps: 100
    start_min: 50.0
    start_max: 100.0
    heading_noise_deg: 0.0
    goal_offset: 0.0
    radar_size: 32
    radar_range: 100.0
    radar_blob: 6.0
    yaw_time_constant: 0.0
    max_yaw_rate_deg: 0.0
    current:
    - 0.0
    - 0.0
  reward:
    sigma_obstacle: 5.0
    sigma_goal: 100.0
    obstacle_weight: 2.0
    normalised: true
    absorbing: true
  expert:
    n_trajectories: 35
    clearance_min: 15.0
    clearance_max: 30.0
    lookahead_min: 40.0
    lookahead_max: 80.0
    gain_min: 0.4
    gain_max: 0.9
    noise_deg: 2.0
  demo_gap:
    tau: null
    speed: null
    helm_noise_deg: null
    radar_speckle: 0.0
    radar_clutter: 0.0
    keep_failures: false
  trpo:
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
    fisher_form: auto
  gail:
    reward_form: positive
    d_lr: 0.0003
    d_epochs: 1
    d_batch: 256
    absorbing: single
    logit_clip: 5.0
    grad_penalty: 0.0
    bc_init: 500
  bc:
    batch_size: 256
    lr: 0.001
    log_every: 50
  train:
    total_steps:
      gail: 49152
      trpo: 49152
      bc: 2000
    torch_threads: 1
    curve_points: 12
  evaluate:
    n_episodes: 15
    expert_seed: 0
    sample_seed: 0
    extended:
      n_episodes: 200
      seed: 1
      heading_noise_deg: 0.0
      goal_offset: 0.0
    shifted:
      n_episodes: 200
      seed: 2
      heading_noise_deg: 10.0
      goal_offset: 15.0
  report:
    ci_level: 0.95
  ablations:
    setups:
    - gaussian_radar
    - categorical_radar
    seeds:
    - 0
    - 1
    - 2
    variants:
      gail_outcome_absorbing:
        method: gail
        note: separate goal and failure absorbing states (this project's earlier default)
        set:
          gail:
            absorbing: outcome
      gail_no_absorbing:
        method: gail
        note: no absorbing state, bootstrap 0 at terminations (Ho and Ermon's GAIL)
        set:
          gail:
            absorbing: none
      gail_demo_gap:
        method: gail
        note: recordings unlike the simulator - slower helm, more helm noise, radar speckle and clutter,
          failures kept
        set:
          demo_gap:
            tau: 1.0
            helm_noise_deg: 4.0
            radar_speckle: 0.3
            radar_clutter: 0.05
            keep_failures: true
      trpo_unnormalised:
        method: trpo
        note: reward without 1/(sigma sqrt(2 pi)) (this project's earlier default)
        set:
          reward:
            normalised: false
      trpo_no_absorbing:
        method: trpo
        note: plain bootstrapping at terminations (no -116 failure value)
        set:
          reward:
            absorbing: false
      gail_inertia_current:
        method: gail
        note: a less agile vessel in a cross current - yaw-rate inertia T = 2 s, at most 10 deg/s (turning
          radius 29 m), 0.5 m/s current; demonstrations recorded under it
        set:
          env:
            yaw_time_constant: 2.0
            max_yaw_rate_deg: 10.0
            current:
            - 0.0
            - 0.5
      trpo_inertia_current:
        method: trpo
        note: the same vessel and current for pure RL
        set:
          env:
            yaw_time_constant: 2.0
            max_yaw_rate_deg: 10.0
            current:
            - 0.0
            - 0.5
      gail_from_scratch:
        method: gail
        note: the study's GAIL - the policy starts from random weights, not from 500 BC updates
        set:
          gail:
            bc_init: 0
      gail_grad_penalty:
        method: gail
        note: a gradient penalty (weight 10) on the discriminator, on top of the BC start
        set:
          gail:
            grad_penalty: 10.0
experts:
  all_pairs_max_states: 4000
splits:
  seed: 2017
  num_eval_targets: 5
  num_starts: 100
  num_train_targets: null
  exclude_lookalikes: null
evaluation:
  seed: 0
  max_steps: 10000
generalisation:
  schedule: drl2
  seed: 0
  targets_per_category: 5
  starts_per_target: 20
  max_steps: 10000
  short_caps:
  - 1000
  traces_per_scene: 2
unseen_scene:
  scene: null
  schedule: il1
  caps:
  - 1000
  - 10000
  seed: 0
coverage:
  seeds: []
  rungs:
  - 5
  - 20
  - 80
  - null
  schedules:
  - il1
  - dagger1
  - drl1
  short_cap: 500
report:
  interval: bootstrap
  bootstrap: 1000
  failures: cap
  aggregation: geometric
train_plan:
  settings:
    drl1:
      scenes:
      - bathroom_02
      - bathroom_03
      - bedroom_03
      - bedroom_04
      - living_room_03
      - living_room_08
      phases:
      - algorithm: drl
        frames: 21504000
        seconds: null
        lr: null
      train:
        hidden: 512
        matmul_dtype: bfloat16
        log_every_updates: 5
        monitor:
          points: 10
          starts_per_target: 10
          max_steps: 500
          seed: 0
          max_train_targets: 20
        env:
          goal_reward: 10.0
          step_reward: -0.01
          collision_penalty: 0.0
          progress_reward: 0.0
          max_episode_steps: 5000
        drl:
          num_envs_per_scene: 512
          envs_per_state: 0.0
          t_max: 5
          gamma: 0.99
          entropy_beta: 0.01
          value_coef: 0.25
          lr: 0.001
          anneal_lr: false
          clip_reward: true
          bootstrap_truncation: false
          loss_from_rollout: true
          grad_clip_norm: 40.0
          grad_clip: global
          loss_reduction: agent_mean
          optimizer: rmsprop
          adam_eps: 1.0e-08
          first_layer: auto
          rmsprop:
            decay: 0.99
            momentum: 0.0
            epsilon: 1.0e-05
            eps_inside_sqrt: false
            init_square_avg: 0.0
        bc:
          forms:
          - current
          - path
    il1:
      scenes:
      - bathroom_02
      - bathroom_03
      - bedroom_03
      - bedroom_04
      - living_room_03
      - living_room_08
      phases:
      - algorithm: bc
        frames: 3000000
        seconds: null
        lr: null
      train:
        hidden: 512
        matmul_dtype: bfloat16
        log_every_updates: 5
        monitor:
          points: 10
          starts_per_target: 10
          max_steps: 500
          seed: 0
          max_train_targets: 20
        bc:
          batch_size: 1024
          lr: 0.001
          anneal_lr: true
          forms:
          - current
          - path
          grad_clip_norm: 40.0
          optimizer: adam
          rmsprop:
            decay: 0.99
            momentum: 0.0
            epsilon: 0.1
            eps_inside_sqrt: true
            init_square_avg: 1.0
    dagger1:
      scenes:
      - bathroom_02
      - bathroom_03
      - bedroom_03
      - bedroom_04
      - living_room_03
      - living_room_08
      phases:
      - algorithm: dagger
        frames: 3000000
        seconds: null
        lr: null
      train:
        hidden: 512
        matmul_dtype: bfloat16
        log_every_updates: 5
        monitor:
          points: 10
          starts_per_target: 10
          max_steps: 500
          seed: 0
          max_train_targets: 20
        dagger:
          batch_size: 1024
          lr: 0.001
          anneal_lr: true
          forms:
          - current
          - path
          grad_clip_norm: 40.0
          optimizer: adam
          rmsprop:
            decay: 0.99
            momentum: 0.0
            epsilon: 0.1
            eps_inside_sqrt: true
            init_square_avg: 1.0
          num_envs_per_scene: 64
          rollout_steps: 40
          updates_per_round: 16
          beta0: 1.0
          beta_decay: 0.5
          max_episode_steps: 200
          seed_with_dataset: true
        bc:
          forms:
          - current
          - path
    drl2:
      scenes:
      - bathroom_02
      - bathroom_03
      - bedroom_03
      - bedroom_04
      - living_room_03
      - living_room_08
      phases:
      - algorithm: drl
        frames: 21504000
        seconds: null
        lr: null
      - algorithm: drl
        frames: 21504000
        seconds: null
        lr: null
      train:
        hidden: 512
        matmul_dtype: bfloat16
        log_every_updates: 5
        monitor:
          points: 10
          starts_per_target: 10
          max_steps: 500
          seed: 0
          max_train_targets: 20
        env:
          goal_reward: 10.0
          step_reward: -0.01
          collision_penalty: 0.0
          progress_reward: 0.0
          max_episode_steps: 5000
        drl:
          num_envs_per_scene: 512
          envs_per_state: 0.0
          t_max: 5
          gamma: 0.99
          entropy_beta: 0.01
          value_coef: 0.25
          lr: 0.001
          anneal_lr: false
          clip_reward: true
          bootstrap_truncation: false
          loss_from_rollout: true
          grad_clip_norm: 40.0
          grad_clip: global
          loss_reduction: agent_mean
          optimizer: rmsprop
          adam_eps: 1.0e-08
          first_layer: auto
          rmsprop:
            decay: 0.99
            momentum: 0.0
            epsilon: 1.0e-05
            eps_inside_sqrt: false
            init_square_avg: 0.0
        bc:
          forms:
          - current
          - path
    il2:
      scenes:
      - bathroom_02
      - bathroom_03
      - bedroom_03
      - bedroom_04
      - living_room_03
      - living_room_08
      phases:
      - algorithm: bc
        frames: 3000000
        seconds: null
        lr: null
      - algorithm: bc
        frames: 3000000
        seconds: null
        lr: null
      train:
        hidden: 512
        matmul_dtype: bfloat16
        log_every_updates: 5
        monitor:
          points: 10
          starts_per_target: 10
          max_steps: 500
          seed: 0
          max_train_targets: 20
        bc:
          batch_size: 1024
          lr: 0.001
          anneal_lr: true
          forms:
          - current
          - path
          grad_clip_norm: 40.0
          optimizer: adam
          rmsprop:
            decay: 0.99
            momentum: 0.0
            epsilon: 0.1
            eps_inside_sqrt: true
            init_square_avg: 1.0
    drl1_il1:
      scenes:
      - bathroom_02
      - bathroom_03
      - bedroom_03
      - bedroom_04
      - living_room_03
      - living_room_08
      phases:
      - algorithm: drl
        frames: 21504000
        seconds: null
        lr: null
      - algorithm: bc
        frames: 3000000
        seconds: null
        lr: null
      train:
        hidden: 512
        matmul_dtype: bfloat16
        log_every_updates: 5
        monitor:
          points: 10
          starts_per_target: 10
          max_steps: 500
          seed: 0
          max_train_targets: 20
        env:
          goal_reward: 10.0
          step_reward: -0.01
          collision_penalty: 0.0
          progress_reward: 0.0
          max_episode_steps: 5000
        drl:
          num_envs_per_scene: 512
          envs_per_state: 0.0
          t_max: 5
          gamma: 0.99
          entropy_beta: 0.01
          value_coef: 0.25
          lr: 0.001
          anneal_lr: false
          clip_reward: true
          bootstrap_truncation: false
          loss_from_rollout: true
          grad_clip_norm: 40.0
          grad_clip: global
          loss_reduction: agent_mean
          optimizer: rmsprop
          adam_eps: 1.0e-08
          first_layer: auto
          rmsprop:
            decay: 0.99
            momentum: 0.0
            epsilon: 1.0e-05
            eps_inside_sqrt: false
            init_square_avg: 0.0
        bc:
          batch_size: 1024
          lr: 0.001
          anneal_lr: true
          forms:
          - current
          - path
          grad_clip_norm: 40.0
          optimizer: adam
          rmsprop:
            decay: 0.99
            momentum: 0.0
            epsilon: 0.1
            eps_inside_sqrt: true
            init_square_avg: 1.0
    il1_drl1:
      scenes:
      - bathroom_02
      - bathroom_03
      - bedroom_03
      - bedroom_04
      - living_room_03
      - living_room_08
      phases:
      - algorithm: bc
        frames: 3000000
        seconds: null
        lr: null
      - algorithm: drl
        frames: 21504000
        seconds: null
        lr: 0.0003
      train:
        hidden: 512
        matmul_dtype: bfloat16
        log_every_updates: 5
        monitor:
          points: 10
          starts_per_target: 10
          max_steps: 500
          seed: 0
          max_train_targets: 20
        env:
          goal_reward: 10.0
          step_reward: -0.01
          collision_penalty: 0.0
          progress_reward: 0.0
          max_episode_steps: 5000
        drl:
          num_envs_per_scene: 512
          envs_per_state: 0.0
          t_max: 5
          gamma: 0.99
          entropy_beta: 0.01
          value_coef: 0.25
          lr: 0.001
          anneal_lr: false
          clip_reward: true
          bootstrap_truncation: false
          loss_from_rollout: true
          grad_clip_norm: 40.0
          grad_clip: global
          loss_reduction: agent_mean
          optimizer: rmsprop
          adam_eps: 1.0e-08
          first_layer: auto
          rmsprop:
            decay: 0.99
            momentum: 0.0
            epsilon: 1.0e-05
            eps_inside_sqrt: false
            init_square_avg: 0.0
        bc:
          batch_size: 1024
          lr: 0.001
          anneal_lr: true
          forms:
          - current
          - path
          grad_clip_norm: 40.0
          optimizer: adam
          rmsprop:
            decay: 0.99
            momentum: 0.0
            epsilon: 0.1
            eps_inside_sqrt: true
            init_square_avg: 1.0
    dagger2:
      scenes:
      - bathroom_02
      - bathroom_03
      - bedroom_03
      - bedroom_04
      - living_room_03
      - living_room_08
      phases:
      - algorithm: dagger
        frames: 3000000
        seconds: null
        lr: null
      - algorithm: dagger
        frames: 3000000
        seconds: null
        lr: null
      train:
        hidden: 512
        matmul_dtype: bfloat16
        log_every_updates: 5
        monitor:
          points: 10
          starts_per_target: 10
          max_steps: 500
          seed: 0
          max_train_targets: 20
        dagger:
          batch_size: 1024
          lr: 0.001
          anneal_lr: true
          forms:
          - current
          - path
          grad_clip_norm: 40.0
          optimizer: adam
          rmsprop:
            decay: 0.99
            momentum: 0.0
            epsilon: 0.1
            eps_inside_sqrt: true
            init_square_avg: 1.0
          num_envs_per_scene: 64
          rollout_steps: 40
          updates_per_round: 16
          beta0: 1.0
          beta_decay: 0.5
          max_episode_steps: 200
          seed_with_dataset: true
        bc:
          forms:
          - current
          - path
    il1_dagger1:
      scenes:
      - bathroom_02
      - bathroom_03
      - bedroom_03
      - bedroom_04
      - living_room_03
      - living_room_08
      phases:
      - algorithm: bc
        frames: 3000000
        seconds: null
        lr: null
      - algorithm: dagger
        frames: 3000000
        seconds: null
        lr: null
      train:
        hidden: 512
        matmul_dtype: bfloat16
        log_every_updates: 5
        monitor:
          points: 10
          starts_per_target: 10
          max_steps: 500
          seed: 0
          max_train_targets: 20
        bc:
          batch_size: 1024
          lr: 0.001
          anneal_lr: true
          forms:
          - current
          - path
          grad_clip_norm: 40.0
          optimizer: adam
          rmsprop:
            decay: 0.99
            momentum: 0.0
            epsilon: 0.1
            eps_inside_sqrt: true
            init_square_avg: 1.0
        dagger:
          batch_size: 1024
          lr: 0.001
          anneal_lr: true
          forms:
          - current
          - path
          grad_clip_norm: 40.0
          optimizer: adam
          rmsprop:
            decay: 0.99
            momentum: 0.0
            epsilon: 0.1
            eps_inside_sqrt: true
            init_square_avg: 1.0
          num_envs_per_scene: 64
          rollout_steps: 40
          updates_per_round: 16
          beta0: 1.0
          beta_decay: 0.5
          max_episode_steps: 200
          seed_with_dataset: true
  prefix:
    drl1-0:
      schedule: drl1
      seed: 0
    il1-0:
      schedule: il1
      seed: 0
    dagger1-0:
      schedule: dagger1
      seed: 0
    drl1-1:
      schedule: drl1
      seed: 1
    il1-1:
      schedule: il1
      seed: 1
    dagger1-1:
      schedule: dagger1
      seed: 1
  train:
    drl1-0:
      schedule: drl1
      seed: 0
      start: drl1
      start_file: models/nav/.end/seed0/drl1.pt
    il1-0:
      schedule: il1
      seed: 0
      start: il1
      start_file: models/nav/.end/seed0/il1.pt
    drl2-0:
      schedule: drl2
      seed: 0
      start: drl1
      start_file: models/nav/.end/seed0/drl1.pt
    il2-0:
      schedule: il2
      seed: 0
      start: il1
      start_file: models/nav/.end/seed0/il1.pt
    drl1_il1-0:
      schedule: drl1_il1
      seed: 0
      start: drl1
      start_file: models/nav/.end/seed0/drl1.pt
    il1_drl1-0:
      schedule: il1_drl1
      seed: 0
      start: il1
      start_file: models/nav/.end/seed0/il1.pt
    dagger1-0:
      schedule: dagger1
      seed: 0
      start: dagger1
      start_file: models/nav/.end/seed0/dagger1.pt
    dagger2-0:
      schedule: dagger2
      seed: 0
      start: dagger1
      start_file: models/nav/.end/seed0/dagger1.pt
    il1_dagger1-0:
      schedule: il1_dagger1
      seed: 0
      start: il1
      start_file: models/nav/.end/seed0/il1.pt
    drl1-1:
      schedule: drl1
      seed: 1
      start: drl1
      start_file: models/nav/.end/seed1/drl1.pt
    il1-1:
      schedule: il1
      seed: 1
      start: il1
      start_file: models/nav/.end/seed1/il1.pt
    drl2-1:
      schedule: drl2
      seed: 1
      start: drl1
      start_file: models/nav/.end/seed1/drl1.pt
    il2-1:
      schedule: il2
      seed: 1
      start: il1
      start_file: models/nav/.end/seed1/il1.pt
    drl1_il1-1:
      schedule: drl1_il1
      seed: 1
      start: drl1
      start_file: models/nav/.end/seed1/drl1.pt
    il1_drl1-1:
      schedule: il1_drl1
      seed: 1
      start: il1
      start_file: models/nav/.end/seed1/il1.pt
    dagger1-1:
      schedule: dagger1
      seed: 1
      start: dagger1
      start_file: models/nav/.end/seed1/dagger1.pt
    dagger2-1:
      schedule: dagger2
      seed: 1
      start: dagger1
      start_file: models/nav/.end/seed1/dagger1.pt
    il1_dagger1-1:
      schedule: il1_dagger1
      seed: 1
      start: il1
      start_file: models/nav/.end/seed1/il1.pt
