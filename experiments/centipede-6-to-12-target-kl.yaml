# Centipede 6 -> 12 again, every transfer-stage PPO update ended at the first minibatch whose
# approx. KL from the rollout's policy exceeds 1.5 (`--target-kl 1.0`, Stable-Baselines3's early
# stop) instead of the reference's 10 full epochs. A diagnostic beside the main spec: with the
# reference's settings one update moves MeMo's policy a median KL of 33 (docs/MEMO.md, "PPO's
# trust region"); a KL of 0.02 froze MeMo's seed 0 at its start (54.7 against 108.7), 1.0 (about
# one epoch) ended it at 127.5. Is the order of the methods on the headline pair PPO's large steps?
# Every method gets the same limit; the pretraining is centipede-6-to-12's (the limit is the
# transfer stage's only).
name: centipede-6-to-12-target-kl
train_robot: ../robots/centipede-6.yaml
transfer_robots: [../robots/centipede-12.yaml]
task: locomotion-frozen
methods: [memo, rl-mlp, rl-modular, nervenet, metamorph]
seeds: [0, 1, 2]
pretraining_from: centipede-6-to-12.yaml
settings: {target_kl: 1.0}
scales:
  smoke:   {expert_steps: 2048, imitation_iterations: 2, transfer_steps: 2048, num_envs: 4, rollout_steps: 64, minibatches: 4, imitation_steps: 64, validation_episodes: 4}
  cpu:     {expert_steps: 1000000, imitation_iterations: 30, transfer_steps: 300000, num_envs: 8, rollout_steps: 256, transfer_rollout_steps: 256, minibatches: 32}
  paper:   {expert_steps: 8000000, imitation_iterations: 175, transfer_steps: 4000000, num_envs: 8, rollout_steps: 2048, transfer_rollout_steps: 256}
