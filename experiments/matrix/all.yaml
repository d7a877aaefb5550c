# The whole experiment matrix of docs/EXPERIMENTS.md, stage by stage in priority order:
#   memo experiment matrix experiments/matrix/all.yaml --scale cpu --runs experiments/runs
# (experiments/run_matrix.sh runs that.) One Ray session runs every stage: a free core takes the
# first ready job of the earliest stage that has one, so a stage's last long jobs run beside the
# next stage's first. Rerun to resume: finished jobs are reused, interrupted ones resume.
#
# A session here gives about 5 core-hours and ends after 2-3 hours, so the order is what the
# issue asks for first, the cheapest rows first: the further pairs' and task transfers' main
# comparison, two cheap diagnostics, then the graph baselines (NerveNet, MetaMorph: half of the
# matrix; one centipede-6 and one claw-4 pretraining serve every spec of the robot, 6 -> 12 and
# 4 -> 5 included, cheapest transfers first, centipede-24 last), then the four pairs complete
# (worm and hybrid from their experts, the ablations), the swimmer and the diagnostics, the worm's and hybrid's
# graph baselines, the rest.
# `benchmarks/matrix_cost.py` says what is left. Spec paths are relative to this file.
stages:
  - title: "the further pairs and task transfers: MeMo, RL (MLP), the fine-tuned expert, RL (Modular)"
    # the task transfers first: their methods list ranks the fine-tuned expert (cheap) before RL (Modular)
    specs: [../centipede-6-task-transfer.yaml, ../claw-4-cube-to-sphere.yaml, ../centipede-6-to-4.yaml,
            ../centipede-6-to-12-broken.yaml, ../centipede-6-to-24.yaml, ../claw-4-to-3.yaml]
    order: method
    methods: [memo, rl-mlp, expert-fine-tune, rl-modular]
  # diagnostics out of turn, an hour of CPU or less each, on the results that disagree with the
  # paper: is the claw's the task's reward, is the terrains' MeMo's teacher (at 3 seeds), is
  # MetaMorph level with MeMo on centipede-4, NerveNet above it on the damaged centipede-12,
  # MeMo's fresh normaliser, there and on 6 -> 12 (30 CPU minutes each), NerveNet's source one
  # (1.5 core-hours)? on the terrains, where the graph baselines fine-tune from their trained
  # statistics, MeMo's and RL (Modular)'s fresh ones (2 core-hours, added 2026-12-24)? on the
  # headline pair, every method's transfer with PPO's steps limited (about 1.3 core-hours, added
  # 2026-12-25: the update's early stop makes it cheaper than the main spec's)?
  - title: "diagnostics: the claw on the reference's reward shape; MeMo taught by RL (Modular) on the terrains; MeMo's normaliser on centipede 6 -> 4, 12 and the damaged 12; NerveNet's on the damaged 12; MeMo's and RL (Modular)'s on the terrains; PPO's step limit on 6 -> 12"
    specs: [../claw-4-to-5-gated.yaml, ../centipede-6-task-transfer-modular-teacher.yaml, ../centipede-6-to-4-pooled.yaml,
            ../centipede-6-to-12-broken-pooled.yaml, ../centipede-6-to-12-pooled.yaml,
            ../centipede-6-to-12-broken-graph-fresh.yaml, ../centipede-6-task-transfer-source-stats.yaml,
            ../centipede-6-to-12-target-kl.yaml]
    order: method
  # the further pairs and terrains the issue asks for first, then 6 -> 12 (the headline pair), 24 last (the costliest)
  - title: "the graph baselines on the centipede (one centipede-6 pretraining; centipede-4 first, 24 last)"
    specs: [../centipede-6-to-4.yaml, ../centipede-6-to-12-broken.yaml, ../centipede-6-task-transfer.yaml,
            ../centipede-6-to-12.yaml, ../centipede-6-to-24.yaml]
    order: spec
    methods: [nervenet, metamorph]
  - title: "the graph baselines on the claw (one claw-4 pretraining)"
    specs: [../claw-4-to-3.yaml, ../claw-4-cube-to-sphere.yaml, ../claw-4-to-5.yaml]
    order: spec
    methods: [nervenet, metamorph]
  - title: "the four pairs: MeMo, its ablations, RL (MLP), RL (Modular) and its noise ablation"
    specs: [../centipede-6-to-12.yaml, ../worm-6-to-10.yaml, ../hybrid-6-to-10.yaml, ../claw-4-to-5.yaml]
    order: method
    methods: [memo, rl-mlp, rl-modular, memo-no-noise, memo-l1, memo-jacobian, rl-modular-noise]
  # the swimmer (an imported robot, not one of the paper's pairs) after the four pairs (moved
  # here from stage 5 on 2026-12-25: the issue's ablations first)
  - title: "the swimmer, the diagnostic and reference-layout specs"
    specs: [../swimmer-6-to-12.yaml, ../claw-4-to-5-log-std-0.yaml, ../claw-4-to-3-log-std-0.yaml,
            ../claw-4-cube-to-sphere-log-std-0.yaml, ../claw-4-to-5-pooled.yaml, ../ref-hybrid-6-to-10.yaml,
            ../ref-worm-6-to-10.yaml, ../centipede-6-task-transfer-new-master.yaml]
    order: method
  # the paper's graph baselines on its other two pairs, last (25 core-hours: each robot its own
  # graph pretraining, and the hybrid's 8 x 1024 transfer rollouts make MetaMorph's update 51 CPU s)
  - title: "the graph baselines on the worm and the hybrid (one worm-6 and one hybrid-6 pretraining)"
    specs: [../worm-6-to-10.yaml, ../hybrid-6-to-10.yaml]
    order: spec
    methods: [nervenet, metamorph]
  - title: "anything left (every method of the further specs)"
    specs: [../centipede-6-to-4.yaml, ../centipede-6-to-12-broken.yaml, ../centipede-6-task-transfer.yaml,
            ../centipede-6-to-24.yaml, ../claw-4-to-3.yaml, ../claw-4-cube-to-sphere.yaml]
    order: method
# the overview written at the end: every spec above (the default), in this order
overview: [../centipede-6-to-12.yaml, ../worm-6-to-10.yaml, ../hybrid-6-to-10.yaml, ../claw-4-to-5.yaml,
           ../swimmer-6-to-12.yaml, ../centipede-6-to-4.yaml, ../centipede-6-to-12-broken.yaml,
           ../centipede-6-task-transfer.yaml, ../centipede-6-to-24.yaml, ../claw-4-to-3.yaml,
           ../claw-4-cube-to-sphere.yaml, ../claw-4-to-5-log-std-0.yaml, ../claw-4-to-3-log-std-0.yaml,
           ../claw-4-cube-to-sphere-log-std-0.yaml, ../claw-4-to-5-pooled.yaml, ../ref-hybrid-6-to-10.yaml,
           ../ref-worm-6-to-10.yaml, ../centipede-6-task-transfer-new-master.yaml,
           ../centipede-6-task-transfer-modular-teacher.yaml, ../claw-4-to-5-gated.yaml,
           ../centipede-6-to-4-pooled.yaml, ../centipede-6-to-12-broken-pooled.yaml,
           ../centipede-6-to-12-pooled.yaml, ../centipede-6-to-12-broken-graph-fresh.yaml,
           ../centipede-6-task-transfer-source-stats.yaml, ../centipede-6-to-12-target-kl.yaml]
