# claw-4 from grasping a cube to grasping a sphere again, every transfer starting its action
# log-std at 0 instead of the reference's -1.0 (as claw-4-to-5-log-std-0 for claw 4 -> 5;
# docs/RESULTS.md, claw section). The pretraining is claw-4-to-5's; only the transfers differ
# (the graph baselines left out, as in claw-4-to-3-log-std-0).
name: claw-4-cube-to-sphere-log-std-0
train_robot: ../robots/claw-4.yaml
task: grasp-cube
transfer_tasks: [grasp-sphere]
methods: [memo, rl-mlp, rl-modular]
seeds: [0, 1, 2]
pretraining_from: claw-4-to-5.yaml
settings: {transfer_log_std_init: 0.0}
scales:
  smoke:   {expert_steps: 2048, imitation_iterations: 2, transfer_steps: 2048, num_envs: 4, rollout_steps: 64, minibatches: 4, imitation_steps: 64, validation_episodes: 4}
  cpu:     {expert_steps: 1000000, imitation_iterations: 30, transfer_steps: 300000, num_envs: 16, rollout_steps: 100, transfer_rollout_steps: 100, minibatches: 32}
  paper:   {expert_steps: 8000000, imitation_iterations: 175, transfer_steps: 4000000, num_envs: 16, rollout_steps: 100, transfer_rollout_steps: 100}
