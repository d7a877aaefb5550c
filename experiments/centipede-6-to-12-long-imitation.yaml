# Does noise injection help once the imitation is longer? centipede-6 -> centipede-12 with
# 3x the DAgger iterations of centipede-6-to-12's cpu scale (90, the paper: 175), MeMo against
# its no-noise ablation only. Every other budget equals centipede-6-to-12's, so its cpu expert
# (same command, same seed) can be reused. Run with the earlier settings; its result is in the
# git history of docs/RESULTS.md (before 2026-12-15's worm re-run), not re-run since.
name: centipede-6-to-12-long-imitation
train_robot: ../robots/centipede-6.yaml
transfer_robots: [../robots/centipede-12.yaml]
task: locomotion-frozen
methods: [memo, memo-no-noise]
seeds: [0]  # one transfer seed: the machine time this was run in; add seeds and rerun, the runner reuses what is done
scales:
  smoke:   {expert_steps: 2048, imitation_iterations: 2, transfer_steps: 2048, num_envs: 4, rollout_steps: 64, minibatches: 4, imitation_steps: 64, validation_episodes: 4}
  cpu:     {expert_steps: 1000000, imitation_iterations: 90, transfer_steps: 300000, num_envs: 8, rollout_steps: 256, transfer_rollout_steps: 256, minibatches: 32}
  paper:   {expert_steps: 8000000, imitation_iterations: 175, transfer_steps: 4000000, num_envs: 8, rollout_steps: 2048, transfer_rollout_steps: 256}
