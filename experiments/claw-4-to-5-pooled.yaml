# claw-4 -> claw-5 again, each modular transfer's normaliser starting from the source's module
# statistics (pooled over the source's instances of each (type, slot), frozen with the modules;
# the global part fresh: `--normalizer pooled`) instead of the reference's fresh statistics. A
# diagnostic beside the main spec, not a retuned main row: one-seed-each probes had MeMo's three
# seeds transfer with it (148.1 / 134.2 / 140.8) where fresh statistics did on two or none
# (docs/MEMO.md, item 10). The pretraining is claw-4-to-5's; only the transfers differ.
name: claw-4-to-5-pooled
train_robot: ../robots/claw-4.yaml
transfer_robots: [../robots/claw-5.yaml]
task: grasp-cube
methods: [memo, rl-mlp, rl-modular, memo-no-noise]
seeds: [0, 1, 2]
pretraining_from: claw-4-to-5.yaml
settings: {transfer_normalizer: pooled}
scales:
  smoke:   {expert_steps: 2048, imitation_iterations: 2, transfer_steps: 2048, num_envs: 4, rollout_steps: 64, minibatches: 4, imitation_steps: 64, validation_episodes: 4}
  cpu:     {expert_steps: 1000000, imitation_iterations: 30, transfer_steps: 300000, num_envs: 16, rollout_steps: 100, transfer_rollout_steps: 100, minibatches: 32}
  paper:   {expert_steps: 8000000, imitation_iterations: 175, transfer_steps: 4000000, num_envs: 16, rollout_steps: 100, transfer_rollout_steps: 100}
