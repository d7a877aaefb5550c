#!/usr/bin/env bash
# Make the published reports of docs/results/made-again/ again from the runs: each spec folder
# there (or the spec names given) gets its `memo experiment report` (REPORT.md, the curves, the
# finals) and, where it publishes one, its `memo experiment robustness` (ROBUSTNESS.md; each run's
# evaluation is cached beside it, so only runs finished since are evaluated); then the overview
# across the main pairs. Everything is written to a temporary folder first and copied into place
# only when every command succeeded, so a failure leaves the published files as they were (and
# no command runs on a tree the script has already changed: the reports' commits stay clean);
# files the commands do not write (a figure made by hand) are kept.
#   [MEMO_RUNS=DIR] experiments/publish_reports.sh [--no-overview] [NAME ...]
# The reports print their command as run from the project's root, with the default --out.
set -euo pipefail
cd "$(dirname "$0")/.."
memo=.venv/bin/memo
runs=${MEMO_RUNS:-experiments/runs}
published=docs/results/made-again
# the overview's specs, in its order (docs/RESULTS.md, "The overview")
overview_specs=(centipede-6-to-12 claw-4-to-5 centipede-6-to-4 centipede-6-to-12-broken centipede-6-to-24
                centipede-6-task-transfer claw-4-to-3 claw-4-cube-to-sphere)

overview=1
if [[ ${1:-} == --no-overview ]]; then overview=0; shift; fi
names=("$@")
if [[ ${#names[@]} -eq 0 ]]; then
  for dir in "$published"/*/; do
    name=$(basename "$dir")
    [[ $name == overview ]] || names+=("$name")
  done
fi

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

make_report() {  # make_report NAME: its report (and robustness) in $tmp/NAME
  local name=$1 spec=experiments/$1.yaml root=$runs/$1/cpu out=$tmp/$1
  if [[ ! -f $spec ]]; then
    echo "publish_reports: $spec not found (a folder of $published names a spec of experiments/)" >&2
    return 1
  fi
  echo "== $name"
  "$memo" experiment report "$spec" --scale cpu --root "$root" --out "$out"
  if [[ -f $published/$name/ROBUSTNESS.md ]]; then
    "$memo" experiment robustness "$spec" --scale cpu --root "$root" --out "$out"
  fi
  sed -i "s| --out $out||" "$out"/*.md
}

for name in "${names[@]}"; do
  make_report "$name"
done

if [[ $overview == 1 ]]; then
  echo "== overview"
  specs=()
  for name in "${overview_specs[@]}"; do specs+=("experiments/$name.yaml"); done
  "$memo" experiment report "${specs[@]}" --scale cpu --runs "$runs" --out "$tmp/overview"
  sed -i "s| --out $tmp/overview| --out $published/overview|" "$tmp/overview"/*.md
  names+=(overview)
fi

for name in "${names[@]}"; do  # every command succeeded: into place
  mkdir -p "$published/$name"
  cp -f "$tmp/$name"/* "$published/$name/"
done
echo "published: ${names[*]} (in $published/)"
