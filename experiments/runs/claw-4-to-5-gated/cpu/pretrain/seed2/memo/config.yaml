stage: imitate
expert: /work/main/experiments/runs/claw-4-to-5-gated/cpu/pretrain/seed2/expert
robot: /work/wt-v3/robots/claw-4.yaml
robot_name: claw-4
family: claw
task: grasp-cube-gated
policy: modular
seed: 2
env_options:
  obs_noise_std: 0.0
  drop_joint_velocities: false
  actuator_strength: 1.0
  ctrl_limit: 1.0
  broken_joints: []
  local_frame: rest
imitation:
  iterations: 30
  num_envs: 16
  steps_per_iter: 256
  lr: 0.007
  batch_size: 512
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
    master_dim: 64
    module_hidden:
    - 32
    - 32
    log_std_init: 0.0
    master_input: full
    critic_input: full
    master_noise: 0.0
    nervenet_update: conv
