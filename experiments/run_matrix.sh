#!/usr/bin/env bash
# The whole experiment matrix of docs/EXPERIMENTS.md at the cpu scale, then the overview across
# every spec; rerun to resume (`memo experiment run` reuses finished jobs and resumes interrupted
# ones).
#   [MEMO_RUNS=DIR] experiments/run_matrix.sh
# Runs go to $MEMO_RUNS/<experiment>/cpu (default experiments/runs, committed: docs/EXPERIMENTS.md), the overview to
# $MEMO_RUNS/OVERVIEW.md. `benchmarks/matrix_cost.py --runs $MEMO_RUNS` says what is left.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${MEMO_RUNS:-experiments/runs}
# Every spec in one invocation, method by method across them (`--order method`): every spec's
# experts, then every spec's MeMo, RL (MLP), RL (Modular), then the pairs' ablations, then the
# graph baselines (more than half of the matrix's cost), so each spec's main comparison is done
# first; a session here ends after 2-3 hours and the next resumes. One invocation, not one per
# group: a core that one spec's dependencies leave idle takes another spec's job (two
# invocations in a row left a core idle for the first's last jobs: 24% of 45 minutes).
pairs=(experiments/centipede-6-to-12.yaml experiments/worm-6-to-10.yaml experiments/hybrid-6-to-10.yaml
       experiments/claw-4-to-5.yaml experiments/swimmer-6-to-12.yaml)
further=(experiments/centipede-6-to-24.yaml experiments/centipede-6-to-4.yaml experiments/centipede-6-to-12-broken.yaml
         experiments/claw-4-to-3.yaml experiments/centipede-6-task-transfer.yaml experiments/claw-4-cube-to-sphere.yaml
         experiments/claw-4-to-5-log-std-0.yaml experiments/claw-4-to-3-log-std-0.yaml
         experiments/claw-4-cube-to-sphere-log-std-0.yaml experiments/claw-4-to-5-pooled.yaml
         experiments/ref-hybrid-6-to-10.yaml experiments/ref-worm-6-to-10.yaml)
echo "== $(date -u +%FT%TZ) ${#pairs[@]} pairs and ${#further[@]} further specs, method by method -> $runs"
.venv/bin/memo experiment run "${pairs[@]}" "${further[@]}" --scale cpu --runs "$runs" --order method
.venv/bin/memo experiment report "${pairs[@]}" "${further[@]}" --scale cpu --runs "$runs" > /dev/null
