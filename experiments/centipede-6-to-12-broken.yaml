# Structure transfer to a damaged robot: centipede-6 -> centipede-12 with 7 of its 46 actuated
# joints broken (motor without effect), on locomotion-frozen. The paper breaks 7 of its 12-leg
# centipede's 70 joints; ours has 46, so 7 is 15%: six leg joints spread over both sides and the
# length of the body, and one body yaw joint.
name: centipede-6-to-12-broken
train_robot: ../robots/centipede-6.yaml
transfer_robots:
  - robot: ../robots/centipede-12.yaml
    name: centipede-12-broken
    broken_joints: [seg0/left_leg/knee, seg1/right_leg/hip_pitch, seg2/left_leg/hip_yaw, seg3/yaw,
                    seg3/right_leg/knee, seg4/left_leg/hip_pitch, seg5/right_leg/hip_yaw]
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
