stage: imitate
expert: /work/main/runs/experiments/hybrid-6-to-10/cpu/pretrain/expert
robot: /work/exp-run/robots/hybrid-6.yaml
robot_name: hybrid-6
family: hybrid
task: locomotion-frozen
policy: modular
seed: 0
env_options: {}
imitation:
  iterations: 30
  num_envs: 8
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
