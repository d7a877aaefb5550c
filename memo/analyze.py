"""`memo analyze`: the paper's singular-value analysis of the master-module interface.

For each module m and each visited state, J_m = d(m's action means) / d(m's latent chunk) is an
S x D matrix (S: the module's joints, D: the chunk width; the other modules' chunks held fixed).
Its singular values divided by the largest one lie in [0, 1]. With noise injection the paper
finds them near 0 (the module listens to a few directions of its chunk: a low-dimensional
interface); without noise, near 1.

RUN/analysis/singular_values.csv   run, type, module, state, index, singular_value, normalised
RUN/analysis/sv_<type>.png         histogram of the normalised values except the largest (= 1),
                                   one series per run when two runs are compared

The states are those a deterministic rollout of the run's own policy visits in the run's own env
(as `memo eval`), normalised with the checkpoint's normaliser as the policy saw them.
"""

from __future__ import annotations

import csv
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from memo.envs import make_env
from memo.errors import RunError
from memo.runs import RunDir, check_robot, load_run_policy, load_run_robot

CSV_NAME = "singular_values.csv"
CSV_COLUMNS = ("run", "type", "module", "state", "index", "singular_value", "normalised")


@dataclass
class TypeSV:
    """One type's singular values in one run: sv [N states, M modules, min(S, D)], largest first."""

    modules: list[str]
    sv: np.ndarray

    @property
    def normalised(self) -> np.ndarray:
        """sv / its Jacobian's largest (a Jacobian that is exactly 0 gives all 0)."""
        top = self.sv[..., :1]
        return np.divide(self.sv, top, out=np.zeros_like(self.sv), where=top > 0)

    @property
    def n_jacobians(self) -> int:
        return self.sv.shape[0] * self.sv.shape[1]

    def rest(self) -> np.ndarray:
        """The normalised values except each Jacobian's largest (what the histogram shows)."""
        return self.normalised[..., 1:].ravel()


@dataclass
class RunSV:
    name: str
    path: Path
    types: dict[str, TypeSV]


@dataclass
class Analysis:
    runs: list[RunSV]
    out: Path
    csv: Path
    pngs: dict[str, Path] = field(default_factory=dict)


# -- the Jacobians ----------------------------------------------------------------------------
def module_jacobians(policy, obs: torch.Tensor) -> dict[str, tuple[list[str], torch.Tensor]]:
    """Normalised obs [B, obs_dim] -> type -> (module names, Jacobians [B, M, S, D]).

    One forward of the modules and one backward per joint over the whole batch, with the chunks
    [B, L, D] as the leaf: joint j of module m, row j of its Jacobian, is the gradient of
    sum_b mean[b, j] with respect to chunks[:, m, :] (states are independent; every other
    chunk is an input held fixed). Nothing is assumed about which chunks a module reads."""
    if getattr(policy.cfg, "kind", None) != "modular":
        raise RunError("the singular-value analysis needs a modular policy")
    part = policy.cfg.partition
    first = np.cumsum([0] + [len(m.joints) for m in part.modules])
    with torch.no_grad():
        chunks = policy.master_output(obs)
    chunks = chunks.detach().clone().requires_grad_(True)
    with torch.enable_grad():
        mean = policy.modules_output(obs, chunks)
        if mean.shape[1] != first[-1]:
            raise RunError(f"the policy gives {mean.shape[1]} actions, its partition {first[-1]} joints")
        rows = []  # rows[j]: [B, D], d mean[:, j] / d chunks[:, module of j, :]
        for mi in range(len(part.modules)):
            for j in range(first[mi], first[mi + 1]):
                (g,) = torch.autograd.grad(mean[:, j].sum(), chunks, retain_graph=True)
                rows.append(g[:, mi, :])
    out = {}
    for t in part.types:
        ids = [mi for mi, m in enumerate(part.modules) if m.type == t]
        jac = torch.stack([torch.stack(rows[first[mi] : first[mi + 1]], dim=1) for mi in ids], dim=1)
        out[t] = ([part.modules[mi].name for mi in ids], jac)
    return out


def singular_values(policy, obs: torch.Tensor, batch: int = 1024) -> dict[str, TypeSV]:
    """type -> TypeSV of the policy's module Jacobians at the states obs [N, obs_dim]."""
    parts: dict[str, list[np.ndarray]] = {}
    names: dict[str, list[str]] = {}
    for start in range(0, obs.shape[0], batch):
        for t, (modules, jac) in module_jacobians(policy, obs[start : start + batch]).items():
            names[t] = modules
            parts.setdefault(t, []).append(torch.linalg.svdvals(jac.double()).numpy())
    return {t: TypeSV(names[t], np.concatenate(parts[t])) for t in parts}


# -- the run and its states -------------------------------------------------------------------
def _run_dir(path: str | Path) -> RunDir:
    """`path`, or `path/memo` for a `memo pretrain` directory."""
    path = Path(path)
    if not (path / "config.yaml").is_file() and (path / "memo" / "config.yaml").is_file():
        path = path / "memo"
    return RunDir.existing(path)


def load_modular_run(path: str | Path):
    """The run's policy (memo.runs.LoadedPolicy); RunError unless it is modular."""
    loaded = load_run_policy(_run_dir(path).path)
    if loaded.policy_config.kind != "modular":
        raise RunError(
            f"{path} holds an {loaded.policy_config.kind} policy; the singular-value analysis needs a modular run "
            "(memo imitate / memo transfer / memo train --policy modular)"
        )
    return loaded


def visited_states(policy, norm, env, n: int, seed: int) -> torch.Tensor:
    """The first n normalised observations [n, obs_dim] of a deterministic (mean-action)
    rollout of `env` (finished envs reset themselves), step by step, env by env."""
    obs = env.reset(seed=seed)
    seen, count = [], 0
    with torch.inference_mode():
        while count < n:
            x = norm(torch.as_tensor(obs, dtype=torch.float32))
            seen.append(x)
            count += x.shape[0]
            obs, *_ = env.step(policy.action_mean(x).clamp(-1.0, 1.0).numpy())
    return torch.cat(seen)[:n].clone()  # outside inference mode: a tensor autograd can use


def run_states(path: str | Path, n: int, seed: int):
    """(policy, normalised visited states [n, obs_dim]) of a modular run."""
    if n < 1:
        raise RunError(f"--states must be at least 1, got {n}")
    loaded = load_modular_run(path)
    robot = load_run_robot(_run_dir(path).path, loaded.config)
    check_robot(robot, loaded.checkpoint["robot"]["partition"], str(loaded.path))
    env = make_env(robot, loaded.config["task"], min(n, 8), seed, loaded.config["env_options"])
    return loaded.policy, visited_states(loaded.policy, loaded.norm, env, n, seed)


# -- the analysis -----------------------------------------------------------------------------
def _names(paths: list[Path]) -> list[str]:
    names = [p.resolve().name for p in paths]
    return [str(p) for p in paths] if len(set(names)) < len(names) else names


def analyze(
    runs: list[str | Path], out: str | Path | None = None, states: int = 2048, seed: int = 12_345
) -> Analysis:
    """Singular values of every module Jacobian of one or two modular runs -> CSV + PNG per type.

    out defaults to RUNS[0]/analysis. Deterministic: the rollout is seeded, the policy's
    actions are its means."""
    paths = [Path(r) for r in runs]
    if not 1 <= len(paths) <= 2:
        raise RunError(f"analyze compares one or two runs, got {len(paths)}")
    results = []
    for name, path in zip(_names(paths), paths, strict=True):
        policy, obs = run_states(path, states, seed)
        results.append(RunSV(name, path, singular_values(policy, obs)))
    out = Path(out) if out is not None else _run_dir(paths[0]).path / "analysis"
    out.mkdir(parents=True, exist_ok=True)
    analysis = Analysis(results, out, out / CSV_NAME)
    write_csv(analysis.csv, results)
    for t in _types(results):
        analysis.pngs[t] = out / f"sv_{re.sub(r'[^A-Za-z0-9_.-]', '_', t)}.png"
        plot_type(analysis.pngs[t], t, results)
    return analysis


def _types(results: list[RunSV]) -> list[str]:
    return list(dict.fromkeys(t for r in results for t in r.types))


def write_csv(path: Path, results: list[RunSV]) -> None:
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(CSV_COLUMNS)
        for r in results:
            for t, tsv in r.types.items():
                normalised = tsv.normalised
                n_states, n_mod, k = tsv.sv.shape
                for s in range(n_states):
                    for m in range(n_mod):
                        for i in range(k):
                            w.writerow(
                                [
                                    r.name, t, tsv.modules[m], s, i,
                                    f"{tsv.sv[s, m, i]:.9g}", f"{normalised[s, m, i]:.9g}",
                                ]
                            )  # fmt: skip


def plot_type(path: Path, type_name: str, results: list[RunSV]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4), dpi=120)
    bins = np.linspace(0.0, 1.0, 41)
    plotted = False
    for r in results:
        tsv = r.types.get(type_name)
        if tsv is None:
            continue
        rest = tsv.rest()
        if rest.size == 0:
            continue
        ax.hist(
            rest,
            bins=bins,
            weights=np.full(rest.size, 1.0 / rest.size),
            histtype="stepfilled",
            alpha=0.45,
            edgecolor="black",
            linewidth=0.6,
            label=f"{r.name} (median {np.median(rest):.2f}, {tsv.n_jacobians} Jacobians)",
        )
        plotted = True
    if plotted:
        ax.legend(fontsize=8)
    else:
        ax.text(
            0.5, 0.5, "one joint per module: only the largest singular value (= 1)",
            ha="center", va="center", transform=ax.transAxes,
        )  # fmt: skip
    ax.set_xlim(0.0, 1.0)
    ax.set_xlabel("singular value / largest singular value (the largest, = 1, excluded)")
    ax.set_ylabel("fraction of values")
    ax.set_title(f"{type_name}: d(module actions) / d(module chunk)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def table(analysis: Analysis) -> str:
    """Per type, per run: Jacobians, and the median and mean of the normalised singular values
    other than the largest."""
    lines = []
    width = max(len(r.name) for r in analysis.runs)
    for t in _types(analysis.runs):
        lines.append(f"{t}  (normalised singular values, largest excluded)")
        lines.append(f"  {'run':<{width}}  {'jacobians':>9}  {'median':>6}  {'mean':>6}")
        for r in analysis.runs:
            tsv = r.types.get(t)
            if tsv is None:
                lines.append(f"  {r.name:<{width}}  {'-':>9}  (no module of this type)")
                continue
            rest = tsv.rest()
            med, mean = (f"{np.median(rest):6.3f}", f"{rest.mean():6.3f}") if rest.size else ("-", "-")
            lines.append(f"  {r.name:<{width}}  {tsv.n_jacobians:>9}  {med:>6}  {mean:>6}")
    return "\n".join(lines)
