"""Shipped pretrained runs: a small, self-contained copy of a modular run, ready for transfer.

`memo transfer --from DIR` reads DIR/config.yaml (env options) and the best checkpoint
(best.pt, else latest.pt) with its policy config, weights, observation normaliser and robot
partition. An export keeps exactly that:

DIR/config.yaml                the source run's config, unchanged
DIR/robot/                     partition.json, spec.yaml (resolved), robot.xml, scene.xml
DIR/checkpoints/best.pt        the weights transfer loads; optimiser, RNG and DAgger data dropped
DIR/checkpoints/policy.json    the network config
DIR/README.md                  robot, task, budget, the commands that made it, its eval return
"""

from __future__ import annotations

import shutil
from pathlib import Path

from memo.errors import RunError
from memo.runs import RunDir, atomic_write_text, save_torch

# What transfer and eval read from a checkpoint; everything else (optimiser state, RNG state,
# return scaler) only matters to --resume, which a shipped run never does.
KEEP_KEYS = ("policy_config", "policy", "normalizer", "robot", "task", "global_step", "iteration")
ROBOT_FILES = ("partition.json", "spec.yaml", "robot.xml", "scene.xml")


def modular_run(path: str | Path) -> RunDir:
    """The run to export: `path` itself, or `path/memo` for a `memo pretrain` directory."""
    path = Path(path)
    if not (path / "config.yaml").is_file() and (path / "memo" / "config.yaml").is_file():
        path = path / "memo"
    return RunDir.existing(path)


def stripped_checkpoint(run: RunDir) -> dict:
    ckpt = run.best_or_latest()
    if ckpt["policy_config"].get("kind") != "modular":
        raise RunError(
            f"{run.path} holds an {ckpt['policy_config'].get('kind')} policy; only modular runs "
            "(`memo imitate`, `memo pretrain`, `memo train --policy modular`) have modules to ship"
        )
    return {k: ckpt[k] for k in KEEP_KEYS if k in ckpt}


def export_pretrained(
    run_dir: str | Path, out_dir: str | Path, episodes: int = 10, force: bool = False
) -> Path:
    """Copy what transfer needs from `run_dir` into `out_dir`; returns `out_dir`."""
    run, out = modular_run(run_dir), Path(out_dir)
    if out.exists() and any(out.iterdir()) and not force:
        raise RunError(f"{out} is not empty; pass --force to replace it")
    ckpt = stripped_checkpoint(run)
    config = run.read_config()
    evaluation = _evaluate(run, episodes)
    if out.exists():
        shutil.rmtree(out)
    (out / "robot").mkdir(parents=True)
    for name in ROBOT_FILES:
        if (run.path / "robot" / name).is_file():
            shutil.copyfile(run.path / "robot" / name, out / "robot" / name)
    shutil.copyfile(run.config_path, out / "config.yaml")
    save_torch(RunDir(out).best, ckpt)
    shutil.copyfile(run.checkpoints / "policy.json", out / "checkpoints" / "policy.json")
    atomic_write_text(out / "README.md", readme(out.name, config, ckpt, evaluation, run.path))
    for f in out.rglob("*"):
        f.chmod(0o755 if f.is_dir() else 0o644)  # atomic writes make private temp files; this is shipped
    return out


def _evaluate(run: RunDir, episodes: int) -> dict | None:
    """Deterministic return of the exported policy (None when episodes=0)."""
    if episodes <= 0:
        return None
    from memo.evaluate import evaluate_run

    return evaluate_run(run.path, episodes)


def _rel(path) -> str:
    """`path` relative to the working directory when inside it: experiment configs hold absolute
    paths, which mean nothing on another machine."""
    try:
        return str(Path(path).resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def _in_repo(path, folder: str) -> str:
    """A robot or task file as a user of this repository names it: relative to the working
    directory, else from its `folder` (robots/, experiments/) on: an experiment ran it from
    another checkout. A built-in task name stays as it is."""
    rel = _rel(path)
    parts = Path(rel).parts
    if Path(rel).is_absolute() and folder in parts:
        return str(Path(*parts[len(parts) - 1 - parts[::-1].index(folder) :]))
    return rel


def _run(path, name: str, role: str) -> str:
    """A run directory relative to the working directory, or within the repository's
    experiments/runs (where the matrix's runs are committed) from another checkout, else
    `runs/<name>/<role>`: the experiment's own folder (named in the README) means nothing
    elsewhere."""
    rel = _rel(path)
    if "experiments/runs/" in Path(rel).as_posix():
        rel = _in_repo(rel, "experiments")
    return f"runs/{name}/{role}" if Path(rel).is_absolute() else rel


def _policy_flags(net: dict) -> str:
    inputs = f"--master-input {net.get('master_input', 'global')} --critic-input {net.get('critic_input', 'global')}"
    return f"--master-dim {net['master_dim']} {inputs}"


def _master_noise_flag(net: dict) -> str:
    """` --master-noise S` for a run trained with noise on its master output, else nothing."""
    return f" --master-noise {net['master_noise']}" if net.get("master_noise") else ""


def _penalty_coef_flag(im: dict) -> str:
    """` --penalty-coef W` where the run's penalty weight is not ImitationConfig's default."""
    from memo.imitation import ImitationConfig

    key = "jacobian_coef" if im["penalty"] == "jacobian" else "penalty_coef"
    if im["penalty"] == "none" or im.get(key, getattr(ImitationConfig, key)) == getattr(ImitationConfig, key):
        return ""
    return f" --penalty-coef {im[key]}"


def _ppo_flags(p: dict) -> str:
    horizon = p.get("lr_horizon_steps")
    return (
        f"--steps {p['total_steps']} --num-envs {p['num_envs']} --num-steps {p['num_steps']} "
        f"--minibatches {p['minibatches']} --epochs {p['epochs']} --lr {p['lr']} --lr-horizon {horizon or 0} "
        f"{'--value-clip' if p.get('clip_value_loss') else '--no-value-clip'} --adv-norm {p.get('adv_norm', 'minibatch')}"
    )


def _role(config: dict) -> str:
    """The folder name a run gets in the README's commands: expert, memo, or its policy kind."""
    if config.get("stage") == "imitate":
        return "memo"
    return "expert" if config["policy"] == "mlp" else config["policy"]


def made_by(config: dict, run_path: Path, name: str = "source") -> list[str]:
    """The `memo` commands equivalent to the ones that made the run, from its config.yaml
    (runs do not record their command line), with portable paths (`_robot`, `_run`). Settings
    a run predates are given their values then (memo.runs reads them so)."""
    if config.get("stage") == "imitate":
        expert = expert_run(config, run_path)
        lines = [] if expert is None else made_by(expert.read_config(), expert.path, name)
        expert_dir = _run(config["expert"] if expert is None else expert.path, name, "expert")
        im = config["imitation"]
        ablation = im["penalty"] if im["penalty"] != "none" else ("none" if im["noise_std"] else "no-noise")
        rollouts = "--stochastic-rollouts" if im["stochastic_rollouts"] else "--deterministic-rollouts"
        labels = "--clip-labels" if im.get("clip_labels", True) else "--raw-labels"
        lines.append(
            f"memo imitate --expert {expert_dir} --out {_run(run_path, name, _role(config))} --iterations {im['iterations']} "
            f"--steps-per-iter {im['steps_per_iter']} --num-envs {im['num_envs']} --lr {im['lr']} "
            f"--batch-size {im['batch_size']} --noise-std {im['noise_std']} --ablation {ablation} "
            f"--penalty-form {im.get('penalty_form', 'per_module')}{_penalty_coef_flag(im)} {rollouts} {labels} "
            f"--val-episodes {im['val_episodes']} {_policy_flags(im['net'])} --seed {config['seed']}"
        )
        return lines
    frame = config["env_options"].get("local_frame", "root")
    return [
        f"memo {config['stage']} {_in_repo(config['robot'], 'robots')} --task {_in_repo(config['task'], 'experiments')} --policy {config['policy']} "
        f"{_ppo_flags(config['ppo'])} {_policy_flags(config['net'])}{_master_noise_flag(config['net'])} "
        f"--local-frame {frame} "
        f"--seed {config['seed']} --out {_run(run_path, name, _role(config))}"
    ]


def expert_run(config: dict, run_path: Path) -> RunDir | None:
    """The expert an imitation run distilled: the directory its config names, else, where that
    is gone (runs moved, e.g. into experiments/runs or a clone of it), the experiment layout's
    sibling `../expert` if it is the same robot's expert at the same seed; None if neither."""
    recorded = RunDir(Path(config["expert"]))
    if recorded.config_path.is_file():
        return recorded
    sibling = RunDir(Path(run_path).parent / "expert")
    if not sibling.config_path.is_file():
        return None
    theirs = sibling.read_config()
    same_robot = Path(theirs.get("robot", "")).name == Path(config.get("robot", "")).name
    return sibling if same_robot and theirs.get("seed") == config.get("seed") else None


def budget(config: dict, ckpt: dict, run_path: Path) -> str:
    steps = f"{ckpt.get('global_step', 0):,} environment steps"
    if config.get("stage") != "imitate":
        return f"PPO, {steps}"
    expert = expert_run(config, run_path)
    ppo = None if expert is None else expert.read_config()["ppo"]["total_steps"]
    return (
        f"expert {'unknown' if ppo is None else f'{ppo:,}'} PPO steps, then "
        f"{config['imitation']['iterations']} DAgger iterations ({steps})"
    )


def readme(name: str, config: dict, ckpt: dict, evaluation: dict | None, run_path: Path) -> str:
    types = ", ".join(sorted(ckpt["robot"]["partition"]["types"]))
    ret = (
        f"{evaluation['return']:.3f} +- {evaluation['return_std']:.3f} (eval return without the action "
        f"penalty {evaluation['eval_return']:.3f}; `memo eval`, {evaluation['episodes']} episodes)"
        if evaluation
        else "not measured"
    )
    commands = "\n".join(made_by(config, run_path, name))
    return f"""# {name}: pretrained MeMo modules

- robot: `{ckpt["robot"]["name"]}` ({ckpt["robot"]["family"]}), module types: {types}
- task: `{ckpt.get("task", config.get("task"))}`
- budget: {budget(config, ckpt, run_path)}
- return of this policy on its own robot: {ret}

Made by (equivalent commands, reconstructed from the run's config.yaml), then
`memo export-pretrained {_run(run_path, name, _role(config))} --out pretrained/{name}` (exported from `{run_path}`):

```
{commands}
```

Use it: `memo transfer --from pretrained/{name} --to NEW_ROBOT.yaml --task {ckpt.get("task")} --steps N --out RUN`
(or `memo demo --from pretrained/{name}`). The checkpoint holds weights, normaliser and partition
only (no optimiser state): it can be transferred and evaluated, not resumed.
"""
