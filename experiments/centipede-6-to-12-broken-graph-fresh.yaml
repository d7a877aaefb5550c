# The damaged centipede-12 again, NerveNet-Conv fine-tuned from fresh observation statistics
# (`settings: graph_transfer_normalizer: fresh`) instead of the source's, which the main spec
# gives every whole-policy transfer (docs/BASELINES.md). A diagnostic beside the main spec and
# centipede-6-to-12-broken-pooled.yaml: there NerveNet-Conv ends far above MeMo (158.3 against
# 105.5), the reverse of the paper, whose NerveNet-Conv is below MeMo on every transfer. The
# reference code starts every transfer's statistics fresh; if the paper's baselines were
# transferred the same way, they started from raw observations. Does NerveNet-Conv here, so
# transferred, fall below MeMo? The pretraining is centipede-6-to-12's; only the transfers differ.
name: centipede-6-to-12-broken-graph-fresh
train_robot: ../robots/centipede-6.yaml
transfer_robots:
  - robot: ../robots/centipede-12.yaml
    name: centipede-12-broken
    broken_joints: [seg0/left_leg/knee, seg1/right_leg/hip_pitch, seg2/left_leg/hip_yaw, seg3/yaw,
                    seg3/right_leg/knee, seg4/left_leg/hip_pitch, seg5/right_leg/hip_yaw]
task: locomotion-frozen
methods: [nervenet]
seeds: [0, 1, 2]
pretraining_from: centipede-6-to-12.yaml
settings: {graph_transfer_normalizer: fresh}
scales:
  smoke:   {expert_steps: 2048, imitation_iterations: 2, transfer_steps: 2048, num_envs: 4, rollout_steps: 64, minibatches: 4, imitation_steps: 64, validation_episodes: 4}
  cpu:     {expert_steps: 1000000, imitation_iterations: 30, transfer_steps: 300000, num_envs: 8, rollout_steps: 256, transfer_rollout_steps: 256, minibatches: 32}
  paper:   {expert_steps: 8000000, imitation_iterations: 175, transfer_steps: 4000000, num_envs: 8, rollout_steps: 2048, transfer_rollout_steps: 256}
