#!/usr/bin/env bash
# The whole experiment matrix of docs/EXPERIMENTS.md at the cpu scale: every stage of
# experiments/matrix/all.yaml in one Ray session, in its priority order, then the overview across
# every spec; rerun to resume (finished jobs are reused, interrupted ones resume).
#   [MEMO_RUNS=DIR] experiments/run_matrix.sh [--dry-run | --status]
# Runs go to $MEMO_RUNS/<experiment>/cpu (default experiments/runs, committed: docs/EXPERIMENTS.md),
# the overview to $MEMO_RUNS/OVERVIEW.md. `benchmarks/matrix_cost.py --runs $MEMO_RUNS` says what
# is left; --dry-run lists each stage's jobs to run, in the order they start; --status says how far
# each stage is (jobs done, running, interrupted and how far, not started) and its core-hours left.
set -euo pipefail
cd "$(dirname "$0")/.."
priced=()  # --status prices the jobs no finished job prices by the updates measured for docs/results
for arg in "$@"; do [[ $arg == --status ]] && priced=(--measured docs/results/matrix-measured.json); done
exec .venv/bin/memo experiment matrix experiments/matrix/all.yaml --scale cpu --runs "${MEMO_RUNS:-experiments/runs}" \
    "$@" "${priced[@]}"
