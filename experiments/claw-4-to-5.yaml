# Structure transfer: claw-4 -> claw-5 on grasp-cube (the paper's comparison, on generated robots).
name: claw-4-to-5
train_robot: ../robots/claw-4.yaml
transfer_robots: [../robots/claw-5.yaml]
task: grasp-cube
methods: [memo, rl-mlp, rl-modular, memo-no-noise, memo-l1, memo-jacobian, rl-modular-noise, nervenet, metamorph]
seeds: [0, 1, 2, 3, 4]  # the paper ran 5 seeds for its grasping results (3 for locomotion)
# As the reference: observation statistics taken in every step (docs/MEMO.md, item 10) and each
# joint's pose at rest, a constant (the task's default local frame "rest", item 11).
scales:
  smoke:   {expert_steps: 2048, imitation_iterations: 2, transfer_steps: 2048, num_envs: 4, rollout_steps: 64, minibatches: 4, imitation_steps: 64, validation_episodes: 4}
  # cpu: the reference's PPO settings (32 minibatches, its transfer rollouts) at budgets for 2 cores
  cpu:     {expert_steps: 1000000, imitation_iterations: 30, transfer_steps: 300000, num_envs: 16, rollout_steps: 100, transfer_rollout_steps: 100, minibatches: 32}
  paper:   {expert_steps: 8000000, imitation_iterations: 175, transfer_steps: 4000000, num_envs: 16, rollout_steps: 100, transfer_rollout_steps: 100}
