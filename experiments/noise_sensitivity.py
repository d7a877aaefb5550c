"""Which observation entries make a transferred policy fragile under raw sensor noise: each
observation field's noise alone, and what that noise is in the run's own normalised units
(docs/RESULTS.md, "Sensor noise, corrected on 2026-12-23": raw noise of 0.05 on every entry left
MeMo 37% of its return on the centipede 6 -> 12, RL (MLP) 68%, while noise of 0.25 of each
entry's std cost neither anything; the structural constants were why).

    .venv/bin/python experiments/noise_sensitivity.py RUN_DIR ... [--std 0.05] [--episodes 16]

For every run (a finished `memo train` / `memo transfer` folder), its final policy
(checkpoints/latest.pt, as `memo experiment robustness`) evaluated deterministically over
`--episodes` episodes of envs seeded 12345: clean, raw Gaussian noise of `--std` on every entry
(the robustness table's "obs noise" condition), then on one observation field at a time (the
global fields, and each local field on every joint), and each of these on the entries that
varied in training only (the robustness table's "sensor noise": memo.evaluate.varying_entries,
std >= 0.001 in the run's normaliser). Beside each field, the noise in the run's
normalised units: `--std` / the normaliser's std of each of its entries, median and max (an
entry the policy saw barely move gets noise of many of its own stds, up to the clip at 10).
Output: one markdown table per run on stdout.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

EVAL_SEED = 12_345


def field_columns(structure) -> dict[str, np.ndarray]:
    """Observation columns of each named field: global fields by name, local fields over every
    joint (prefixed "joint ")."""
    cols, start = {}, 0
    for name, size in structure.global_fields:
        cols[name] = np.arange(start, start + size)
        start += size
    local, start = structure.local_index, 0  # [n_joints, local_dim]
    for name, size in structure.local_fields:
        cols[f"joint {name}"] = local[:, start : start + size].reshape(-1)
        start += size
    return cols


def noisy_norm(norm, columns: np.ndarray | None, std: float, seed: int):
    """The run's normaliser after raw Gaussian noise of `std` on `columns` (None: every entry)."""
    from memo.evaluate import raw_noise_then

    entries = np.ones(norm.mean.shape[0], dtype=bool)
    if columns is not None:
        entries[:] = False
        entries[columns] = True
    return raw_noise_then(norm, std, seed, entries)


def sensitivity(run_dir: Path, std: float, episodes: int) -> list[dict]:
    from memo.envs import make_env
    from memo.evaluate import varying_entries
    from memo.ppo import evaluate
    from memo.runs import RunDir, load_run_policy, load_run_robot

    cfg = RunDir.existing(run_dir).read_config()
    robot = load_run_robot(run_dir, cfg)
    loaded = load_run_policy(run_dir, robot, "latest")
    env = make_env(robot, cfg["task"], min(episodes, 8), EVAL_SEED, cfg["env_options"])
    norm = loaded.norm
    inv_std = 1.0 / np.sqrt(norm.var + norm.eps)
    rows = []
    varying = np.flatnonzero(varying_entries(norm))
    conditions = [("clean", None, 0.0), ("every entry", None, std), ("every varying entry", varying, std)]
    for name, cols in field_columns(env.observation_structure).items():
        conditions.append((name, cols, std))
        if not np.isin(cols, varying).all():
            conditions.append((f"{name}, varying entries", np.intersect1d(cols, varying), std))
    for name, cols, s in conditions:
        if cols is not None and len(cols) == 0:
            continue
        fn = noisy_norm(norm, cols, s, EVAL_SEED) if s else norm
        result = evaluate(env, loaded.policy, fn, episodes, seed=EVAL_SEED)
        z = std * inv_std[cols] if cols is not None else std * inv_std
        rows.append({"noise on": name, "eval_return": result["eval_return"], "z": z, "entries": len(z)})
    return rows


def markdown(run_dir: Path, rows: list[dict], std: float) -> str:
    clean = rows[0]["eval_return"]
    lines = [
        f"### {run_dir}",
        "",
        f"| noise {std:g} on | entries | return | of clean | noise / entry std: median | max |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        share = f"{r['eval_return'] / clean:.0%}" if clean > 0 else "-"
        z = "-" if r["noise on"] == "clean" else f"{np.median(r['z']):.2f} | {np.max(r['z']):.2f}"
        lines.append(f"| {r['noise on']} | {r['entries']} | {r['eval_return']:.1f} | {share} | {z} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--std", type=float, default=0.05)
    ap.add_argument("--episodes", type=int, default=16)
    args = ap.parse_args()
    torch.set_num_threads(1)
    for run in args.runs:
        print(markdown(run, sensitivity(run, args.std, args.episodes), args.std))


if __name__ == "__main__":
    main()
