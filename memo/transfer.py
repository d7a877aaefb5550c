"""`memo transfer`: reuse pretrained modules on an edited robot and train a fresh master.

The new robot's modular policy is built from its own partition; every module type that also
exists in the pretrained run is loaded (joint slots, local obs size and chunk size checked)
and frozen, the log-std is set (paper: -1.0) and a new master and critic are trained by PPO.
The normaliser's local-obs statistics travel with the modules (pooled over the instances of
each (type, slot)) and stay fixed while the modules are frozen: a frozen module must keep
seeing its inputs scaled as in pretraining.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from memo.envs import load_robot, make_env
from memo.errors import RunError
from memo.networks import PolicyConfig, build_policy
from memo.normalize import RunningNorm
from memo.ppo import PPO, PPOConfig
from memo.runs import RunDir
from memo.train import (
    NetConfig,
    RunSpec,
    check_same_robot,
    checkpoint_state,
    policy_config,
    run_ppo,
    start_or_resume,
)


def shared_types(src: PolicyConfig, dst: PolicyConfig, train_missing: bool) -> tuple[list[str], list[str]]:
    """(types to load, types to train from scratch); RunError on a mismatch or a missing type."""
    src_types, dst_types = src.partition["types"], dst.partition["types"]
    if src.structure["local_dim"] != dst.structure["local_dim"]:
        raise RunError(
            f"local observation size differs: pretrained {src.structure['local_dim']}, new {dst.structure['local_dim']}"
        )
    if src.master_dim != dst.master_dim or tuple(src.module_hidden) != tuple(dst.module_hidden):
        raise RunError("pretrained module sizes (master_dim / module_hidden) differ from the new policy's")
    load, missing = [], []
    for t, slots in dst_types.items():
        if t not in src_types:
            missing.append(t)
        elif src_types[t]["slots"] != slots["slots"]:
            raise RunError(
                f"module type {t!r}: pretrained joint slots {src_types[t]['slots']} != new {slots['slots']}"
            )
        else:
            load.append(t)
    if missing and not train_missing:
        raise RunError(
            f"the pretrained run has no module of type(s) {missing} (it has {sorted(src_types)}); "
            "pass --train-missing to train them from scratch"
        )
    return load, missing


def load_modules(policy, src_state: dict, types: list[str], freeze: bool) -> None:
    """Copy each type's slot networks from a pretrained modular state dict; freeze if asked."""
    for t in types:
        prefix = f"modules_by_type.{t}."
        sub = {k[len(prefix) :]: v for k, v in src_state.items() if k.startswith(prefix)}
        policy.modules_by_type[t].load_state_dict(sub)
        for p in policy.modules_by_type[t].parameters():
            p.requires_grad_(not freeze)


def slot_ids(cfg: PolicyConfig) -> dict[tuple[str, int], list[int]]:
    """(type, slot) -> joint ids (partition order) of every instance."""
    out: dict[tuple[str, int], list[int]] = {}
    j = 0
    for m in cfg.partition["modules"]:
        for k in range(len(m["joints"])):
            out.setdefault((m["type"], k), []).append(j)
            j += 1
    return out


def transfer_normalizer(
    src_norm: RunningNorm, src: PolicyConfig, dst: PolicyConfig, types: list[str], freeze: bool
) -> RunningNorm:
    """Fresh global statistics; local statistics of loaded types pooled from the source."""
    norm = RunningNorm(dst.obs_dim, clip=src_norm.clip)
    q, gs, gd = dst.structure["local_dim"], src.structure["global_dim"], dst.structure["global_dim"]
    src_slots, dst_slots = slot_ids(src), slot_ids(dst)
    for (t, k), joints in dst_slots.items():
        if t not in types:
            continue
        rows = np.array([gs + j * q + np.arange(q) for j in src_slots[(t, k)]])  # [instances, q]
        means, vars_ = src_norm.mean[rows], src_norm.var[rows]
        mean, var = means.mean(0), vars_.mean(0) + means.var(0)  # pooled moments
        for j in joints:
            cols = gd + j * q + np.arange(q)
            norm.mean[cols], norm.var[cols] = mean, var
            norm.count[cols] = src_norm.count[rows].mean()
            norm.update_mask[cols] = not freeze
    return norm


def transfer(
    from_run,
    robot_path,
    task: str,
    out,
    ppo: PPOConfig,
    seed: int = 0,
    fine_tune: bool = False,
    train_missing: bool = False,
    log_std: float = -1.0,
    resume: bool = False,
    show_progress: bool = True,
) -> RunDir:
    robot = load_robot(robot_path)
    src_run = RunDir.existing(from_run)
    src_ckpt = src_run.best_or_latest()
    src_cfg = PolicyConfig.from_dict(src_ckpt["policy_config"])
    if src_cfg.kind != "modular":
        raise RunError(
            f"{from_run} holds an {src_cfg.kind} policy; transfer needs modules "
            "(a `memo imitate` run or `memo train --policy modular`)"
        )
    run = RunDir.open(out, resume)
    if resume:
        spec = RunSpec.from_dict(run.read_config())
        check_same_robot(spec, robot, run)
        spec.ppo.total_steps = max(ppo.total_steps, spec.ppo.total_steps)
    else:
        net = NetConfig(
            master_dim=src_cfg.master_dim, module_hidden=src_cfg.module_hidden, log_std_init=log_std
        )
        spec = RunSpec(
            "transfer",
            str(robot_path),
            robot.name,
            robot.spec.kind,
            task,
            "modular",
            seed,
            ppo,
            net,
            src_run.read_config().get("env_options", {}),
            {"from": str(from_run), "fine_tune": fine_tune, "train_missing": train_missing},
        )
    env = make_env(robot, spec.task, spec.ppo.num_envs, spec.seed, spec.env_options)
    pcfg = policy_config("modular", env, spec.net)
    load, missing = shared_types(src_cfg, pcfg, spec.extra["train_missing"])
    spec.extra.update(loaded_types=load, trained_types=missing)
    policy = build_policy(pcfg)
    freeze = not spec.extra["fine_tune"]
    load_modules(policy, src_ckpt["policy"], load, freeze)
    with torch.no_grad():
        policy.log_std.fill_(spec.net.log_std_init)
    policy.log_std.requires_grad_(False)  # fixed exploration noise, as in the paper's transfer
    norm = transfer_normalizer(
        RunningNorm.from_state_dict(src_ckpt["normalizer"]), src_cfg, pcfg, load, freeze
    )
    trainer = PPO(env, policy, spec.ppo, seed=spec.seed, norm=norm)
    start_or_resume(run, trainer, spec, pcfg, robot, resume)
    run_ppo(
        run,
        trainer,
        lambda: checkpoint_state(trainer, spec, pcfg, robot),
        resume,
        f"transfer -> {robot.name}",
        show_progress,
    )
    return run


def loaded_type_names(run: str | Path) -> list[str]:
    return list(RunDir.existing(run).read_config()["extra"]["loaded_types"])
