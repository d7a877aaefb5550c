"""How far a new master can steer trained claw modules: the largest singular value of
d(module's actions) / d(its master chunk), on one synthetic protocol for this project's MeMo runs
and for the reference's shipped claw-4 model (docs/MEMO.md, after item 11).

    .venv/bin/python experiments/module_steerability.py RUN_OR_CHECKPOINT ... \
        [--reference best_model.pt]

The protocol (the same on both sides, float64, 512 draws per module type, seed 0): the chunk ~
U(-1, 1)^D, each joint's angle and velocity ~ N(0, 1) clamped to +-3, every other local entry 0
(the pose entries, constants at rest, normalise to 0). `--reference` reads
`pretrained_models/AllRelClawGraspCube-v0-fs=5/.../models/best_model.pt` of `MeganTj/MeMo` (a
pickled (actor, ob_rms) of its own classes, read here with stand-ins, weights only); its modules
are `decoder.lst_modules[i].curr_controller[slot]`, input [14 local entries (angle, velocity, 12
pose); 64 chunk] -> 32 -> 32 -> 1.
"""

from __future__ import annotations

import argparse
import pickle
import types
from pathlib import Path

import numpy as np
import torch

DRAWS = 512


def largest_sv(slot_fns, chunk_dim: int, n_local: int, g: torch.Generator) -> list[float]:
    """One module: `slot_fns[s](local [n_local], chunk [D])` -> that joint's action mean."""
    out = []
    for _ in range(DRAWS):
        chunk = (torch.rand(chunk_dim, generator=g, dtype=torch.float64) * 2 - 1).requires_grad_()
        rows = []
        for f in slot_fns:
            local = torch.zeros(n_local, dtype=torch.float64)
            local[:2] = torch.randn(2, generator=g, dtype=torch.float64).clamp(-3, 3)  # angle, velocity
            rows.append(torch.autograd.grad(f(local, chunk).squeeze(), chunk)[0])
        out.append(torch.linalg.svdvals(torch.stack(rows))[0].item())
    return out


def mlp_fn(layers, local_first: bool):
    """Tanh MLP over [local; chunk] (reference) or [chunk; local] (ours), linear output."""

    def f(local, chunk):
        x = torch.cat([local, chunk] if local_first else [chunk, local])
        for i, (w, b) in enumerate(layers):
            x = x @ w + b
            x = torch.tanh(x) if i < len(layers) - 1 else x
        return x

    return f


def ours(path: Path) -> dict[str, list[float]]:
    from memo.networks.config import load_policy

    ckpt = path / "checkpoints" / "best.pt" if path.is_dir() else path
    pol, _ = load_policy(ckpt)
    names = [n for n, _ in pol.cfg.structure.local_fields]
    if names[:2] != ["angle", "velocity"]:
        raise SystemExit(f"{ckpt}: local observation starts {names[:2]}, expected angle, velocity")
    g, res = torch.Generator().manual_seed(0), {}
    for t, net in pol.modules_by_type.items():
        fns = [
            mlp_fn(
                [
                    (w[s].detach().double(), b[s, 0].detach().double())
                    for w, b in zip(net.weights, net.biases, strict=True)
                ],
                False,
            )
            for s in range(net.n_slots)
        ]
        res[t] = largest_sv(fns, pol.master_dim, pol.cfg.structure.local_dim, g)
    return res


class _Standin:
    def __init__(self, *a, **k):
        pass

    def __setstate__(self, state):
        self.__dict__.update(state) if isinstance(state, dict) else setattr(self, "_state", state)


def reference(path: Path) -> dict[str, list[float]]:
    made: dict[str, type] = {}

    class Unpickler(pickle.Unpickler):
        def find_class(self, module, name):
            if module.startswith(("a2c_ppo_acktr", "baselines")):
                return made.setdefault(f"{module}.{name}", type(name, (_Standin,), {"__module__": module}))
            return super().find_class(module, name)

    pm = types.ModuleType("standin_pickle")
    pm.Unpickler, pm.load = Unpickler, pickle.load
    actor, _ = torch.load(path, map_location="cpu", pickle_module=pm, weights_only=False)
    modules = actor._modules["decoder"]._modules["lst_modules"]._modules
    g, res = torch.Generator().manual_seed(0), {}
    for i, name in ((0, "arm"), (1, "finger")):
        slots = modules[str(i)]._modules["curr_controller"]._modules
        fns = []
        for s in sorted(slots, key=int):
            seq = slots[s]._modules["0"]._modules["1"]._modules["model"]._modules
            fns.append(
                mlp_fn(
                    [
                        (
                            seq[k]._parameters["weight"].detach().double().T,
                            seq[k]._parameters["bias"].detach().double(),
                        )
                        for k in ("0", "2", "4")
                    ],
                    True,
                )
            )
        res[name] = largest_sv(fns, 64, 14, g)
    return res


def row(label: str, res: dict[str, list[float]]) -> str:
    cells = [
        f"{np.median(v):.2f} ({np.percentile(v, 10):.2f}, {np.percentile(v, 90):.2f})" for v in res.values()
    ]
    return f"| {label} | " + " | ".join(cells) + " |"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="*", type=Path, help="MeMo runs (or their .pt checkpoints)")
    ap.add_argument("--reference", type=Path, help="the reference's claw best_model.pt")
    args = ap.parse_args()
    results = [(f"reference {args.reference.name}", reference(args.reference))] if args.reference else []
    results += [(str(run), ours(run)) for run in args.runs]
    if not results:
        ap.error("name a run or --reference")
    types_ = sorted({t for _, res in results for t in res})
    print("largest singular value of d(actions)/d(chunk), median (p10, p90)\n")
    print("| modules | " + " | ".join(types_) + " |\n|" + " --- |" * (len(types_) + 1))
    for label, res in results:
        print(row(label, {t: res[t] for t in types_}))


if __name__ == "__main__":
    main()
