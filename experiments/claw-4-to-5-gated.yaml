# claw-4 -> claw-5 on the reference's reward shape (`grasp-cube-gated`, morphogen/tasks/config.py:
# the lift paid only while every fingertip is at the cube, unclipped, no action penalty, no reset
# noise, 1.25 s episodes). Why: on this project's grasp task RL (MLP) learns from scratch in about
# 100k steps and ends ahead of MeMo; is that the task's reward, which pays a lift with any finger
# under the cube? Its own experts, imitations and transfers (a different task: nothing shared
# with claw-4-to-5); MeMo against RL (MLP) at the paper's 5 grasping seeds.
name: claw-4-to-5-gated
train_robot: ../robots/claw-4.yaml
transfer_robots: [../robots/claw-5.yaml]
task: grasp-cube-gated
methods: [memo, rl-mlp]
seeds: [0, 1, 2, 3, 4]
scales:
  smoke:   {expert_steps: 2048, imitation_iterations: 2, transfer_steps: 2048, num_envs: 4, rollout_steps: 64, minibatches: 4, imitation_steps: 64, validation_episodes: 4}
  cpu:     {expert_steps: 1000000, imitation_iterations: 30, transfer_steps: 300000, num_envs: 16, rollout_steps: 100, transfer_rollout_steps: 100, minibatches: 32}
  paper:   {expert_steps: 8000000, imitation_iterations: 175, transfer_steps: 4000000, num_envs: 16, rollout_steps: 100, transfer_rollout_steps: 100}
