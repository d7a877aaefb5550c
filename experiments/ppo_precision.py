"""Does float32 change a PPO update, where the reference code runs in float64?

For each of the first UPDATES updates of a matrix-style job (a MeMo transfer, RL (MLP) from
scratch, or a graph baseline's fine-tuned transfer), the update is run again from the same state
and the same rollout with the policy, the rollout, the flat parameters and Adam in float64
(`torch.set_default_dtype(torch.float64)`, what the reference's `train_rl.py` sets), the same
minibatch order and clip, beside the job's own float32 update. The job then goes on from its float32 update. Printed per update:

- approx. KL (PPO's own, the mean over the update's minibatches) in float32 and in float64;
- the update's size: the RMS over the rollout's states and joints of how far it moved the
  action means (float32), and the RMS of the float64 update's means minus the float32 one's;
  their ratio is the share of the update that precision changes;
- as a yardstick, the same float32 update with its minibatches drawn in another order, and the
  control: a float32 replica, which must repeat the job's own update to the last bit.

    .venv/bin/python experiments/ppo_precision.py memo [--from IMITATION_RUN] [--to ROBOT] [--updates N]
    .venv/bin/python experiments/ppo_precision.py mlp [--to ROBOT] [--updates N]
    .venv/bin/python experiments/ppo_precision.py nervenet | metamorph [--from PRETRAINING_RUN] [--to ROBOT]
    .venv/bin/python experiments/ppo_precision.py mlp --replica-epochs 3   # or --replica-clip 1e9

With --replica-epochs or --replica-clip the replicas run those PPO settings instead of the job's
(the job itself is unchanged): the comparison is then between the float32 and float64 replicas,
and the control column is left empty.

Defaults: the centipede 6 -> 12 matrix's seed-0 imitation (a graph baseline: its seed-0
pretraining) and robots/centipede-12.yaml, rollouts
of 8 x 256 steps, 32 minibatches, 10 epochs, seed 0, 3 updates (docs/MEMO.md, "Two differences
kept"). About a minute of one core per update.
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import math
import sys
import tempfile
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from ppo_trust_region import KINDS, ROOT, job_command, run_patched  # noqa: E402  (a sibling script)


def replica(trainer, dtype: torch.dtype, changes: dict, reshuffle: bool = False):
    """A PPO trainer that shares nothing with `trainer`: its policy, flat parameters, Adam state
    and generator copied and cast to `dtype`, its config with `changes`; with `reshuffle`, a
    generator of another seed instead (other minibatches of the same rollout). Call it under
    torch.set_default_dtype(dtype): the flat parameters and the update's buffers take it."""
    import memo.ppo as ppo

    twin = type(trainer).__new__(type(trainer))
    twin.cfg = dataclasses.replace(trainer.cfg, **changes)
    twin.env, twin.update_idx = trainer.env, trainer.update_idx
    twin.policy = copy.deepcopy(trainer.policy).to(dtype)
    twin.params = [p for p in twin.policy.parameters() if p.requires_grad]
    twin.flat = ppo.FlatParameters(twin.params)
    twin.opt = torch.optim.Adam([twin.flat.data], lr=trainer.cfg.lr, eps=1e-5, fused=True)
    # A deep copy: load_state_dict keeps (does not copy) moments already of the right dtype,
    # and the replica's steps would then move the job's own.
    twin.opt.load_state_dict(copy.deepcopy(trainer.opt.state_dict()))
    twin.gen = torch.Generator().manual_seed(12345)
    if not reshuffle:
        twin.gen.set_state(trainer.gen.get_state())
    twin._critic_thread = None  # the critic's gradients are the same either way (ppo.PPO)
    return twin


def replica_update(trainer, rollout: dict, update, dtype: torch.dtype, changes: dict, reshuffle=False):
    """(a replica after `update`, PPO.update unpatched, on `rollout`; its stats), all in dtype."""
    default = torch.get_default_dtype()
    torch.set_default_dtype(dtype)
    try:
        twin = replica(trainer, dtype, changes, reshuffle)
        return twin, update(twin, {k: v.to(dtype) for k, v in rollout.items()})
    finally:
        torch.set_default_dtype(default)


def action_means(policy, obs: torch.Tensor) -> torch.Tensor:
    with torch.no_grad():
        return policy.action_mean(obs.to(next(policy.parameters()).dtype)).double()


def rms(x: torch.Tensor) -> float:
    return x.pow(2).mean().sqrt().item()


def compare_updates(args: list[str], updates: int, changes: dict | None = None) -> list[dict]:
    """Run the `memo` command `args`; each of its first `updates` updates is run again by a
    float64, a float32 and a reshuffled float32 replica (with the PPO settings `changes`)."""
    import memo.ppo as ppo

    changes = changes or {}
    rows: list[dict] = []
    update = ppo.PPO.update

    def compared(self, rollout):
        if len(rows) >= updates:
            return update(self, rollout)
        obs = rollout["obs"].reshape(-1, rollout["obs"].shape[-1]).clone()
        before = action_means(self.policy, obs)
        twin32, out32 = replica_update(self, rollout, update, torch.float32, changes)
        twin64, out64 = replica_update(self, rollout, update, torch.float64, changes)
        shuffled, _ = replica_update(self, rollout, update, torch.float32, changes, reshuffle=True)
        own = update(self, rollout)
        after32 = action_means(twin32.policy, obs)
        control = rms(action_means(self.policy, obs) - after32) if not changes else math.nan
        rows.append(
            {
                "kl32": out32["approx_kl"],
                "kl64": out64["approx_kl"],
                "size": rms(after32 - before),
                "gap": rms(action_means(twin64.policy, obs) - after32),
                "reshuffled": rms(action_means(shuffled.policy, obs) - after32),
                "control": control,
            }
        )
        return own

    run_patched(ppo.PPO, "update", compared, args)
    return rows


def print_table(title: str, rows: list[dict]) -> None:
    print(title)
    print(
        "| update | approx KL, float32 | float64 | update size (RMS of the means' change) "
        "| float64 - float32 (RMS) | share | other minibatches - float32 | control |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for i, r in enumerate(rows, 1):
        share = r["gap"] / r["size"] if r["size"] > 0 else math.nan
        control = "" if math.isnan(r["control"]) else f"{r['control']:.3g}"
        print(
            f"| {i} | {r['kl32']:.4g} | {r['kl64']:.4g} | {r['size']:.4g} | {r['gap']:.3g} "
            f"| {share:.0%} | {r['reshuffled']:.3g} | {control} |"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("kind", choices=KINDS)
    ap.add_argument("--from", dest="source", type=Path, help="the imitation or graph pretraining run")
    ap.add_argument("--to", type=Path, default=ROOT / "robots/centipede-12.yaml")
    ap.add_argument("--updates", type=int, default=3)
    ap.add_argument("--replica-epochs", type=int, help="the replicas' PPO epochs (the job's: 10)")
    ap.add_argument("--replica-clip", type=float, help="the replicas' ratio clip (the job's: 0.2)")
    args = ap.parse_args()
    changes = {"epochs": args.replica_epochs, "clip": args.replica_clip}
    changes = {k: v for k, v in changes.items() if v is not None}
    with tempfile.TemporaryDirectory() as tmp:
        cmd = job_command(args.kind, args.source, args.to, 2048 * args.updates, Path(tmp) / "run")
        rows = compare_updates(cmd, args.updates, changes)
    settings = ", ".join(f"{k} {v}" for k, v in changes.items()) or "the job's settings"
    print_table(f"{args.kind} -> {args.to.name}: each update in float32 and in float64 ({settings})", rows)


if __name__ == "__main__":
    main()
