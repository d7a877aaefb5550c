"""Evaluate a finished transfer run's zero-shot again and compare it with its zero_shot.json.

    .venv/bin/python experiments/check_zero_shot.py RUN_DIR... [--fix]

A transfer writes zero_shot.json (the policy as loaded, deterministic episodes) when it starts.
Until 2026-12-24 a resume kept it, so a run begun under one memo and resumed under another kept
the first one's zero-shot (docs/RESULTS.md, task transfer: 24 such runs); a resume now evaluates
it again and replaces a different one with a warning (memo.transfer.record_zero_shot), and this
script checks a finished run, or one resumed before that. Each run's
recorded command (its experiment-job.json) is run again for one PPO update into a temporary
folder, with one torch thread as the runner sets it, and the two zero-shots compared as a resume
compares them (memo.transfer.same_zero_shot): "same" or "DIFFERENT". --fix copies the new zero_shot.json over a different one. A new
master's initialisation is seeded by the run's --seed, so a transfer with one evaluates the same
draw again. About 10 CPU seconds a run.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from memo.transfer import ZERO_SHOT, same_zero_shot


def one_update(args: list[str], out: Path) -> list[str]:
    """The recorded `memo transfer` command, for one rollout's steps, into `out`."""
    args = list(args)
    rollout = int(args[args.index("--num-envs") + 1]) * int(args[args.index("--num-steps") + 1])
    args[args.index("--steps") + 1] = str(rollout)
    args[args.index("--out") + 1] = str(out)
    return args


def zero_shot_again(run: Path) -> Path:
    """Run the run's command again for one update in a temporary folder; its zero_shot.json."""
    job = json.loads((run / "experiment-job.json").read_text())
    if job["args"][0] != "transfer":
        raise SystemExit(f"{run}: not a transfer run ({job['args'][0]})")
    scratch = Path(tempfile.mkdtemp(prefix="zero-shot-"))
    cmd = [sys.executable, "-m", "memo.cli", *one_update(job["args"], scratch / "run"), "--quiet"]
    done = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "MEMO_THREADS": "1"})
    if done.returncode:
        raise SystemExit(f"{run}: the command failed:\n{done.stdout[-2000:]}{done.stderr[-2000:]}")
    return scratch / "run" / ZERO_SHOT


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--fix", action="store_true", help="copy the new zero-shot over a different one")
    args = ap.parse_args()
    for run in args.runs:
        fresh = zero_shot_again(run)
        try:
            old, new = (json.loads(path.read_text()) for path in (run / ZERO_SHOT, fresh))
            same = same_zero_shot(old, new)
            print(
                f"{run}: recorded {old['eval_return']:.2f}, again {new['eval_return']:.2f}: "
                f"{'same' if same else 'DIFFERENT'}",
                flush=True,
            )
            if args.fix and not same:
                shutil.copy(fresh, run / ZERO_SHOT)
        finally:
            shutil.rmtree(fresh.parents[1], ignore_errors=True)


if __name__ == "__main__":
    main()
