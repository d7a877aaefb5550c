# Structure transfer on robots no one here wrote: dm_control's swimmer generator at 6 and 12 links
# (robots/imported/make_swimmers.py writes them and imports them with the automatic partition:
# one `segment` type, 5 and 11 modules), swimming along +x (no contacts; MuJoCo's fluid model from
# the swimmer's own density). NerveNet's classic transfer, on someone else's model files.
name: swimmer-6-to-12
train_robot: ../robots/imported/swimmer-6
transfer_robots: [../robots/imported/swimmer-12]
task: tasks/swim.yaml  # dm_control's control step, forward velocity only (the file says why)
methods: [memo, rl-mlp, rl-modular]
seeds: [0, 1, 2]
scales:
  smoke:   {expert_steps: 2048, imitation_iterations: 2, transfer_steps: 2048, num_envs: 4, rollout_steps: 64, minibatches: 4, imitation_steps: 64, validation_episodes: 4}
  cpu:     {expert_steps: 1000000, imitation_iterations: 30, transfer_steps: 300000, num_envs: 8, rollout_steps: 256, transfer_rollout_steps: 256, minibatches: 32}
  paper:   {expert_steps: 8000000, imitation_iterations: 175, transfer_steps: 4000000, num_envs: 8, rollout_steps: 2048, transfer_rollout_steps: 256}
