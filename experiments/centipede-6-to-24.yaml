# Structure transfer: centipede-6 -> centipede-24 on locomotion-frozen (one of the paper's further structure transfers).
name: centipede-6-to-24
train_robot: ../robots/centipede-6.yaml
transfer_robots: [../robots/centipede-24.yaml]
task: locomotion-frozen
methods: [memo, rl-mlp, rl-modular, nervenet, metamorph]
seeds: [0, 1, 2]
# the expert, imitation and baselines' pretraining: centipede-6-to-12's runs (pretrained once, transferred to many)
pretraining_from: centipede-6-to-12.yaml
scales:
  smoke:   {expert_steps: 2048, imitation_iterations: 2, transfer_steps: 2048, num_envs: 4, rollout_steps: 64, minibatches: 4, imitation_steps: 64, validation_episodes: 4}
  # cpu: the reference's PPO settings (32 minibatches, its transfer rollouts) at budgets for 2 cores
  cpu:     {expert_steps: 1000000, imitation_iterations: 30, transfer_steps: 300000, num_envs: 8, rollout_steps: 256, transfer_rollout_steps: 256, minibatches: 32}
  paper:   {expert_steps: 8000000, imitation_iterations: 175, transfer_steps: 4000000, num_envs: 8, rollout_steps: 2048, transfer_rollout_steps: 256}
