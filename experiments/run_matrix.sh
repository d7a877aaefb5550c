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
# First the four pairs (whose pretraining the others reuse) and the swimmer, method by method
# across them: every pair's main comparison (MeMo, RL (MLP), RL (Modular), no noise) before any
# pair's further ablations, since a session here ends after 2-3 hours and the next resumes.
pairs=(experiments/centipede-6-to-12.yaml experiments/worm-6-to-10.yaml experiments/hybrid-6-to-10.yaml
       experiments/claw-4-to-5.yaml experiments/swimmer-6-to-12.yaml)
# Then the further transfers method by method across them: every spec's MeMo, RL (MLP) and
# RL (Modular) before the graph baselines, which are two thirds of the matrix's cost.
further=(experiments/centipede-6-to-24.yaml experiments/centipede-6-to-4.yaml experiments/centipede-6-to-12-broken.yaml
         experiments/claw-4-to-3.yaml experiments/centipede-6-task-transfer.yaml experiments/claw-4-cube-to-sphere.yaml
         experiments/claw-4-to-5-log-std-0.yaml experiments/claw-4-to-3-log-std-0.yaml
         experiments/claw-4-cube-to-sphere-log-std-0.yaml experiments/claw-4-to-5-pooled.yaml
         experiments/ref-hybrid-6-to-10.yaml experiments/ref-worm-6-to-10.yaml)
echo "== $(date -u +%FT%TZ) ${#pairs[@]} pairs -> $runs"
.venv/bin/memo experiment run "${pairs[@]}" --scale cpu --runs "$runs" --order method
echo "== $(date -u +%FT%TZ) ${#further[@]} further specs, method by method -> $runs"
.venv/bin/memo experiment run "${further[@]}" --scale cpu --runs "$runs" --order method
.venv/bin/memo experiment report "${pairs[@]}" "${further[@]}" --scale cpu --runs "$runs" > /dev/null
