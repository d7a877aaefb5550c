#!/usr/bin/env bash
# The whole experiment matrix of docs/EXPERIMENTS.md at the cpu scale, in order (the four pairs,
# whose pretraining the others reuse, first), then the overview across every spec; rerun to
# resume (`memo experiment run` reuses finished jobs and resumes interrupted ones).
#   [MEMO_RUNS=DIR] experiments/run_matrix.sh
# Runs go to $MEMO_RUNS/<experiment>/cpu (default runs/experiments), the overview to
# $MEMO_RUNS/OVERVIEW.md. `benchmarks/matrix_cost.py --runs $MEMO_RUNS` says what is left.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${MEMO_RUNS:-runs/experiments}
specs=(experiments/centipede-6-to-12.yaml experiments/worm-6-to-10.yaml experiments/hybrid-6-to-10.yaml
       experiments/claw-4-to-5.yaml experiments/swimmer-6-to-12.yaml
       experiments/centipede-6-to-24.yaml experiments/centipede-6-to-4.yaml experiments/centipede-6-to-12-broken.yaml
       experiments/claw-4-to-3.yaml experiments/centipede-6-task-transfer.yaml experiments/claw-4-cube-to-sphere.yaml)
# One Ray session for all of them: the cores stay busy across specs (jobs are submitted spec by
# spec, method by method; a shared pretraining once).
echo "== $(date -u +%FT%TZ) ${#specs[@]} specs -> $runs"
.venv/bin/memo experiment run "${specs[@]}" --scale cpu --runs "$runs"
.venv/bin/memo experiment report "${specs[@]}" --scale cpu --runs "$runs" > /dev/null
