# The terrains again, MeMo's and RL (Modular)'s whole pretrained policy fine-tuned from the
# observation statistics it was trained with (`--normalizer source`) instead of the reference's
# fresh ones. A diagnostic beside the main spec, not a retuned main row: in
# centipede-6-task-transfer.yaml the graph baselines (and the fine-tuned expert) start from
# their trained statistics, MeMo and RL (Modular) from fresh ones, as the reference's terrain
# transfer does; does that difference account for part of the order? The pretraining is
# centipede-6-to-12's; only the transfers differ.
name: centipede-6-task-transfer-source-stats
train_robot: ../robots/centipede-6.yaml
task: locomotion-frozen
transfer_tasks: [locomotion-ridged, locomotion-gap, locomotion-stepped]
methods: [memo, rl-modular]
seeds: [0, 1, 2]
pretraining_from: centipede-6-to-12.yaml
settings: {transfer_normalizer: source}
scales:
  smoke:   {expert_steps: 2048, imitation_iterations: 2, transfer_steps: 2048, num_envs: 4, rollout_steps: 64, minibatches: 4, imitation_steps: 64, validation_episodes: 4}
  cpu:     {expert_steps: 1000000, imitation_iterations: 30, transfer_steps: 300000, num_envs: 8, rollout_steps: 256, transfer_rollout_steps: 256, minibatches: 32}
  paper:   {expert_steps: 8000000, imitation_iterations: 175, transfer_steps: 4000000, num_envs: 8, rollout_steps: 2048, transfer_rollout_steps: 256}
