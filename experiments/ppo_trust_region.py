"""How far one PPO update moves a policy: the approx. KL and clip fraction of every minibatch of
the first update, epoch by epoch, for a MeMo transfer (a fresh master over frozen modules), for
RL (MLP) from scratch, or for a graph baseline fine-tuned whole, with the matrix job's settings (docs/MEMO.md, "PPO's trust region in
the transfer").

    .venv/bin/python experiments/ppo_trust_region.py memo [--from IMITATION_RUN] [--to ROBOT]
    .venv/bin/python experiments/ppo_trust_region.py mlp [--to ROBOT]
    .venv/bin/python experiments/ppo_trust_region.py nervenet | metamorph [--from PRETRAINING_RUN] [--to ROBOT]

Defaults: the centipede 6 -> 12 matrix's seed-0 imitation (a graph baseline: its seed-0
pretraining) and robots/centipede-12.yaml, one
rollout of 8 x 256 steps, 32 minibatches, 10 epochs, seed 0 (as `memo experiment run` writes
the job; the run goes to a temporary folder). The statistics are PPO's own (memo.ppo
policy_loss: approx. KL (ratio - 1) - log ratio, clip fraction |ratio - 1| > 0.2), one per
minibatch, in the order the update takes them. About a minute of one core each.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import torch

ROOT = Path(__file__).resolve().parents[1]
PRETRAINING = ROOT / "experiments/runs/centipede-6-to-12/cpu/pretrain/seed0"
IMITATION = PRETRAINING / "memo"
KINDS = ["memo", "mlp", "nervenet", "metamorph"]
SETTINGS = ["--task", "locomotion-frozen", "--num-envs", "8", "--num-steps", "256"]
SETTINGS += ["--minibatches", "32", "--seed", "0", "--quiet"]


def run_patched(cls, name: str, replacement, args: list[str]) -> None:
    """Run the `memo` command `args` with cls.name replaced by `replacement` (restored after)."""
    from typer.testing import CliRunner

    from memo.cli import app

    original = getattr(cls, name)
    setattr(cls, name, replacement)
    try:
        result = CliRunner().invoke(app, args)
    finally:
        setattr(cls, name, original)
    if result.exit_code != 0:
        raise SystemExit(f"{result.output}\n{result.exception!r}") from result.exception


def job_command(kind: str, source: Path | None, to: Path, steps: int, out: Path) -> list[str]:
    """The matrix job's `memo` command: MeMo's transfer from `source` (default: the 6 -> 12
    matrix's seed-0 imitation), RL (MLP) on `to`, or a graph baseline's fine-tuned transfer
    from `source` (default: the matrix's seed-0 pretraining of that kind)."""
    if kind == "mlp":
        cmd = ["train", str(to), "--policy", "mlp", "--local-frame", "module"]
        return cmd + SETTINGS + ["--steps", str(steps), "--out", str(out)]
    source = source or PRETRAINING / kind
    cmd = ["transfer", "--from", str(source), "--to", str(to), "--log-std-mode", "learned"]
    cmd += ["--normalizer", "fresh" if kind == "memo" else "source"]
    cmd += ["--master-input", "full", "--critic-input", "full"]
    cmd += [] if kind == "memo" else ["--fine-tune"]
    return cmd + SETTINGS + ["--steps", str(steps), "--out", str(out)]


def first_update_stats(args: list[str]) -> torch.Tensor:
    """[epochs x minibatches, 4] STAT_NAMES of the first update of the `memo` command `args`."""
    import memo.ppo as ppo

    seen: list[torch.Tensor] = []
    backward = ppo.PPO._backward

    def recording(self, mb):
        stats = backward(self, mb)
        seen.append(stats.detach().clone())
        return stats

    run_patched(ppo.PPO, "_backward", recording, args)
    return torch.stack(seen)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("kind", choices=KINDS)
    ap.add_argument("--from", dest="source", type=Path, help="the imitation or graph pretraining run")
    ap.add_argument("--to", type=Path, default=ROOT / "robots/centipede-12.yaml")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        stats = first_update_stats(job_command(args.kind, args.source, args.to, 2048, Path(tmp) / "run"))
    epochs = stats.view(10, -1, 4)  # STAT_NAMES: pg_loss, v_loss, approx_kl, clipfrac
    print(f"{args.kind}: the first update, {epochs.shape[1]} minibatches an epoch")
    print("| epoch | approx KL, first minibatch | mean | max | clip fraction, mean |")
    print("| --- | --- | --- | --- | --- |")
    for e, rows in enumerate(epochs):
        kl, clip = rows[:, 2], rows[:, 3]
        print(f"| {e} | {kl[0]:.4f} | {kl.mean():.4f} | {kl.max():.4f} | {clip.mean():.2f} |")


if __name__ == "__main__":
    main()
