# The worm 6 -> 10 pair again on the paper's own layout of the robot (robots/reference/: the
# reference's segments, legs and their hinges, and its modules, several segments' joints each;
# docs/MEMO.md, "The robots' module layouts"), to see whether the layout is what separates our
# worm-6-to-10 result from the paper's. The same settings and budgets as worm-6-to-10.
name: ref-worm-6-to-10
train_robot: ../robots/reference/ref-worm-6
transfer_robots: [../robots/reference/ref-worm-10]
task: locomotion-frozen
methods: [memo, rl-mlp, rl-modular, memo-no-noise]
seeds: [0, 1, 2]
scales:
  smoke:   {expert_steps: 2048, imitation_iterations: 2, transfer_steps: 2048, num_envs: 4, rollout_steps: 64, minibatches: 4, imitation_steps: 64, validation_episodes: 4}
  # cpu: the reference's PPO settings (32 minibatches, its transfer rollouts) at budgets for 2 cores
  cpu:     {expert_steps: 1000000, imitation_iterations: 30, transfer_steps: 300000, num_envs: 8, rollout_steps: 256, transfer_rollout_steps: 1024, minibatches: 32}
  paper:   {expert_steps: 8000000, imitation_iterations: 175, transfer_steps: 4000000, num_envs: 8, rollout_steps: 2048, transfer_rollout_steps: 1024}
