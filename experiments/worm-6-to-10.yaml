# Structure transfer: worm-6 -> worm-10 on locomotion-frozen (the paper's comparison, on generated robots).
name: worm-6-to-10
train_robot: ../robots/worm-6.yaml
transfer_robots: [../robots/worm-10.yaml]
task: locomotion-frozen
methods: [memo, rl-mlp, rl-modular, memo-no-noise, memo-l1, memo-jacobian, rl-modular-noise, nervenet, metamorph]
seeds: [0, 1, 2]
scales:
  smoke:   {expert_steps: 2048, imitation_iterations: 2, transfer_steps: 2048, num_envs: 4, rollout_steps: 64, minibatches: 4, imitation_steps: 64, validation_episodes: 4}
  # cpu: the reference's PPO settings (32 minibatches, its transfer rollouts) at budgets for 2 cores
  cpu:     {expert_steps: 1000000, imitation_iterations: 30, transfer_steps: 300000, num_envs: 8, rollout_steps: 256, transfer_rollout_steps: 1024, minibatches: 32}
  paper:   {expert_steps: 8000000, imitation_iterations: 175, transfer_steps: 4000000, num_envs: 8, rollout_steps: 2048, transfer_rollout_steps: 1024}
