# claw-4 -> claw-5 again, every transfer starting its action log-std at 0 (std 1, as RL (MLP) from
# scratch does) instead of the reference's -1.0. Why: on this project's grasp task a fresh master
# over the frozen modules explores too little at std 0.37 to get off the ground, even on claw-4
# itself (docs/RESULTS.md, claw section). The pretraining is claw-4-to-5's (the same experts,
# imitations and RL (Modular) runs); only the transfers differ.
name: claw-4-to-5-log-std-0
train_robot: ../robots/claw-4.yaml
transfer_robots: [../robots/claw-5.yaml]
task: grasp-cube
methods: [memo, rl-mlp, rl-modular, memo-no-noise]
seeds: [0, 1, 2]
pretraining_from: claw-4-to-5.yaml
settings: {transfer_log_std_init: 0.0}
scales:
  smoke:   {expert_steps: 2048, imitation_iterations: 2, transfer_steps: 2048, num_envs: 4, rollout_steps: 64, minibatches: 4, imitation_steps: 64, validation_episodes: 4}
  cpu:     {expert_steps: 1000000, imitation_iterations: 30, transfer_steps: 300000, num_envs: 16, rollout_steps: 100, transfer_rollout_steps: 100, minibatches: 32}
  paper:   {expert_steps: 8000000, imitation_iterations: 175, transfer_steps: 4000000, num_envs: 16, rollout_steps: 100, transfer_rollout_steps: 100}
