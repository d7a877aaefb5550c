# centipede-6 -> centipede-4 again, each modular transfer's normaliser starting from the source's
# module statistics (pooled over the source's instances of each (type, slot), frozen with the
# modules; the global part fresh: `--normalizer pooled`) instead of the reference's fresh ones.
# A diagnostic beside the main spec, not a retuned main row: on centipede 6 -> 4 the graph
# baselines, which fine-tune from the source's statistics, start at 159-215 where MeMo's new
# master starts at 29, and MetaMorph ends level with MeMo; does MeMo's normaliser account for
# part of that? The pretraining is centipede-6-to-12's; only the transfers differ.
name: centipede-6-to-4-pooled
train_robot: ../robots/centipede-6.yaml
transfer_robots: [../robots/centipede-4.yaml]
task: locomotion-frozen
methods: [memo, rl-modular]
seeds: [0, 1, 2]
pretraining_from: centipede-6-to-12.yaml
settings: {transfer_normalizer: pooled}
scales:
  smoke:   {expert_steps: 2048, imitation_iterations: 2, transfer_steps: 2048, num_envs: 4, rollout_steps: 64, minibatches: 4, imitation_steps: 64, validation_episodes: 4}
  cpu:     {expert_steps: 1000000, imitation_iterations: 30, transfer_steps: 300000, num_envs: 8, rollout_steps: 256, transfer_rollout_steps: 256, minibatches: 32}
  paper:   {expert_steps: 8000000, imitation_iterations: 175, transfer_steps: 4000000, num_envs: 8, rollout_steps: 2048, transfer_rollout_steps: 256}
