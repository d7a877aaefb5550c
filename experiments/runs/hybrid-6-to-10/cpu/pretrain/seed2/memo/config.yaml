stage: imitate
expert: /work/main/experiments/runs/hybrid-6-to-10/cpu/pretrain/seed2/expert
robot: /work/wt-v3/robots/hybrid-6.yaml
robot_name: hybrid-6
family: hybrid
task: locomotion-frozen
policy: modular
seed: 2
env_options:
  obs_noise_std: 0.0
  drop_joint_velocities: false
  actuator_strength: 1.0
  ctrl_limit: 1.0
  broken_joints: []
  local_frame: module
imitation:
  iterations: 30
  num_envs: 8
  steps_per_iter: 256
  lr: 0.002
  batch_size: 1024
  noise_std: 1.0
  penalty: none
  penalty_coef: 0.001
  jacobian_coef: 1.0
  penalty_form: reference
  val_episodes: 50
  stochastic_rollouts: false
  clip_labels: false
  net:
    hidden:
    - 64
    - 64
    master_dim: 128
    module_hidden:
    - 32
    - 32
    log_std_init: 0.0
    master_input: full
    critic_input: full
    master_noise: 0.0
    nervenet_update: conv
