stage: imitate
expert: runs/experiments/claw-4-to-5/cpu/pretrain/expert
robot: /work/main/robots/claw-4.yaml
robot_name: claw-4
family: claw
task: grasp-cube
policy: modular
seed: 0
env_options: {}
imitation:
  iterations: 30
  num_envs: 16
  steps_per_iter: 256
  lr: 0.002
  batch_size: 1024
  noise_std: 1.0
  penalty: none
  penalty_coef: 0.001
  val_episodes: 50
  stochastic_rollouts: true
  net:
    hidden:
    - 64
    - 64
    master_dim: 128
    module_hidden:
    - 32
    - 32
    log_std_init: 0.0
