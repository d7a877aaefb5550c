# Centipede 6 -> 12 again, MeMo's transfer normaliser starting from the source's module
# statistics (pooled over the source's instances of each (type, slot), frozen with the modules;
# the global part fresh: `--normalizer pooled`) instead of the reference's fresh ones. A
# diagnostic beside the main spec, as centipede-6-to-4-pooled.yaml and
# centipede-6-to-12-broken-pooled.yaml: the graph baselines fine-tune from the source's
# statistics; on the damaged centipede-12 the source's statistics lifted MeMo from 105.5 to 142.8
# (3 seeds). Does the headline pair move alike? The pretraining is centipede-6-to-12's; only the
# transfers differ.
name: centipede-6-to-12-pooled
train_robot: ../robots/centipede-6.yaml
transfer_robots: [../robots/centipede-12.yaml]
task: locomotion-frozen
methods: [memo]
seeds: [0, 1, 2]
pretraining_from: centipede-6-to-12.yaml
settings: {transfer_normalizer: pooled}
scales:
  smoke:   {expert_steps: 2048, imitation_iterations: 2, transfer_steps: 2048, num_envs: 4, rollout_steps: 64, minibatches: 4, imitation_steps: 64, validation_episodes: 4}
  cpu:     {expert_steps: 1000000, imitation_iterations: 30, transfer_steps: 300000, num_envs: 8, rollout_steps: 256, transfer_rollout_steps: 256, minibatches: 32}
  paper:   {expert_steps: 8000000, imitation_iterations: 175, transfer_steps: 4000000, num_envs: 8, rollout_steps: 2048, transfer_rollout_steps: 256}
