stage: transfer
robot: /work/wt-v3/robots/worm-10.yaml
robot_name: worm-10
family: worm
task: locomotion-frozen
policy: modular
seed: 0
ppo:
  total_steps: 300000
  num_envs: 8
  num_steps: 1024
  lr: 0.0003
  anneal_lr: true
  lr_horizon_steps: 8000000
  epochs: 10
  minibatches: 32
  gamma: 0.995
  gae_lambda: 0.95
  clip: 0.2
  target_kl: null
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  norm_adv: true
  adv_norm: batch
  clip_value_loss: true
  normalize_obs: true
  obs_norm_update: step
  scale_reward: true
  collect_threads: 1
  update_threads: 1
  critic_thread: null
net:
  hidden:
  - 64
  - 64
  master_dim: 128
  module_hidden:
  - 32
  - 32
  log_std_init: -1.0
  master_input: full
  critic_input: full
  master_noise: 0.0
  nervenet_update: conv
env_options:
  obs_noise_std: 0.0
  drop_joint_velocities: false
  actuator_strength: 1.0
  ctrl_limit: 1.0
  broken_joints: []
  local_frame: module
extra:
  from: /work/main/experiments/runs/worm-6-to-10/cpu/pretrain/seed0/rl-modular
  fine_tune: false
  load_master: false
  train_missing: false
  log_std: -1.0
  log_std_mode: learned
  normalizer: fresh
  master_input: full
  critic_input: full
  zero_shot_episodes: 8
  loaded_types:
  - segment
  trained_types: []
