"""`memo transfer`: reuse pretrained modules on an edited robot and train a fresh master.

The new robot's modular policy is built from its own partition; every module type that also
exists in the pretrained run is loaded (joint slots, local obs size and chunk size checked)
and frozen, and a new master and critic are trained by PPO. On the same robot and a new task
(the reference's locomotion task transfer) `--load-master --fine-tune` starts from the whole
pretrained policy instead: its master too, every weight trained, the critic new; an MLP run
(the expert) transfers the same way, to a new task only. As in the reference code, by
default the log-std is a new parameter initialised to -1.0 and learned, and the observation
normaliser starts fresh over every dimension. The earlier choices stay available
(`TransferConfig`): a fixed log-std, and local statistics pooled from the source per
(type, slot) and frozen with the modules.

The baselines that read the body graph (NerveNet, MetaMorph: docs/BASELINES.md) transfer
through the same function: the new robot gets a policy of the pretrained run's kind and sizes,
and `load_groups` copies every weight group the two share by name (each node / token type's
networks and the networks all nodes share), frozen unless fine-tuned; what the new robot has
and the source has not (a new type with --train-missing, positions beyond the source's) and the
critic start fresh.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import torch

from memo.envs import load_robot, make_env, new_env_options, robot_family
from memo.errors import RunError
from memo.networks import GRAPH_KINDS, NetConfig, PolicyConfig, build_policy, policy_config
from memo.normalize import RunningNorm
from memo.ppo import PPO, PPOConfig
from memo.runs import (
    RunDir,
    RunSpec,
    check_same_robot,
    checkpoint_state,
    load_run_checkpoint,
    run_ppo,
    start_or_resume,
)

LOG_STD_MODES = ("learned", "fixed")
NORMALIZERS = ("fresh", "pooled", "source")


@dataclass
class TransferConfig:
    """How the pretrained modules are reused (defaults: the reference code's transfer)."""

    fine_tune: bool = False  # train the loaded modules too
    # load the pretrained master as well (the reference's --load-master): the same robot's
    # layout on a new task; the master is trained either way
    load_master: bool = False
    train_missing: bool = False  # train types the pretrained run lacks from scratch
    log_std: float = -1.0  # initial action log-std (paper: -1.0)
    log_std_mode: str = "learned"  # learned (reference) | fixed at log_std
    # fresh over every dim (reference) | pooled source local stats | source: the source's statistics
    # mapped onto the new robot (as zero-shot reads them) and updated from there (fine-tuning)
    normalizer: str = "fresh"
    master_input: str = "full"  # what the new master reads: full obs (reference) | global part
    critic_input: str = "full"
    # Deterministic episodes of the policy as loaded, before any training (zero_shot.json): the
    # graph baselines' zero-shot transfer; for MeMo's new master, the untrained start (0: skip).
    zero_shot_episodes: int = 8

    def __post_init__(self):
        if self.log_std_mode not in LOG_STD_MODES:
            raise RunError(f"log_std_mode must be one of {LOG_STD_MODES}, got {self.log_std_mode!r}")
        if self.normalizer not in NORMALIZERS:
            raise RunError(f"normalizer must be one of {NORMALIZERS}, got {self.normalizer!r}")

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_extra(cls, extra: dict) -> TransferConfig:
        """From a transfer run's stored config (`extra` also holds what was loaded)."""
        names = set(cls.__dataclass_fields__)
        return cls(**{k: v for k, v in extra.items() if k in names})


def shared_types(src: PolicyConfig, dst: PolicyConfig, train_missing: bool) -> tuple[list[str], list[str]]:
    """(types to load, types to train from scratch); RunError on a mismatch or a missing type."""
    src_types, dst_types = src.partition.types, dst.partition.types
    if src.structure.local_dim != dst.structure.local_dim:
        raise RunError(
            f"local observation size differs: pretrained {src.structure.local_dim}, new {dst.structure.local_dim}"
        )
    if src.master_dim != dst.master_dim or tuple(src.module_hidden) != tuple(dst.module_hidden):
        raise RunError("pretrained module sizes (master_dim / module_hidden) differ from the new policy's")
    load, missing = [], []
    for t, slots in dst_types.items():
        if t not in src_types:
            missing.append(t)
        elif src_types[t] != slots:
            raise RunError(
                f"module type {t!r}: pretrained joint slots {list(src_types[t])} != new {list(slots)}"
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


def load_master_weights(policy, src_state: dict, src: PolicyConfig, dst: PolicyConfig) -> None:
    """Copy the pretrained master into `policy` (it stays trainable). Only a robot with the
    source's observation layout and modules has the source's master shapes: a new robot needs
    a new master (RunError, naming the first weight that differs)."""
    if src.master_input != dst.master_input:
        raise RunError(
            f"--load-master: the pretrained master reads the {src.master_input!r} observation, "
            f"the new policy's the {dst.master_input!r} one; pass --master-input {src.master_input}"
        )
    prefix = "master."
    sub = {k[len(prefix) :]: v for k, v in src_state.items() if k.startswith(prefix)}
    own = policy.master.state_dict()
    for k, v in own.items():
        if k not in sub or sub[k].shape != v.shape:
            shape = "missing" if k not in sub else tuple(sub[k].shape)
            raise RunError(
                f"--load-master: pretrained master weight {k!r} is {shape}, the new robot's "
                f"{tuple(v.shape)}: a master transfers only to the robot it was trained on "
                "(task transfer); a new robot needs a new master (drop --load-master)"
            )
    policy.master.load_state_dict(sub)


def _matching(patterns: tuple[str, ...], state: dict) -> list[str]:
    """Keys of `state` named by `patterns` (a pattern ending in "." names every key under it)."""
    return [k for k in state if any(k.startswith(p) if p.endswith(".") else k == p for p in patterns)]


def load_groups(
    policy, src_state: dict, src: PolicyConfig, dst: PolicyConfig, train_missing: bool, freeze: bool
) -> tuple[list[str], list[str], list[str]]:
    """Copy a graph policy's shared weights from a pretrained state dict of the same kind.

    The policy names its weight groups (`transfer_groups()`: per node / token type, and shared
    by every node); a type group is loaded when the source has it, every shared group always
    (shapes checked, RunError on a mismatch), and `load_partial` copies what is loaded in part
    (MetaMorph's position embeddings of the positions both robots have). Loaded parameters
    are frozen if `freeze`. Returns (types loaded, types trained from scratch, partial loads).
    """
    for t, slots in dst.partition.types.items() if dst.partition is not None else ():
        if t in src.partition.types and src.partition.types[t] != slots:
            raise RunError(
                f"module type {t!r}: pretrained joint slots {list(src.partition.types[t])} != new {list(slots)}"
            )
    typed, shared = policy.transfer_groups()
    own = policy.state_dict()
    load = [t for t, pats in typed.items() if _matching(pats, src_state)]
    missing = [t for t in typed if t not in load]
    if missing and not train_missing:
        raise RunError(
            f"the pretrained run has no node type(s) {missing}; pass --train-missing to train them from scratch"
        )
    sub = {}
    for name, pats in [*((t, typed[t]) for t in load), *shared.items()]:
        for k in _matching(pats, own):
            if k not in src_state:
                raise RunError(f"the pretrained {src.kind} policy has no weight {k!r} (group {name!r})")
            if src_state[k].shape != own[k].shape:
                raise RunError(
                    f"weight {k!r} (group {name!r}): pretrained shape {tuple(src_state[k].shape)} "
                    f"!= new {tuple(own[k].shape)}: the two policies' sizes or observations differ"
                )
            sub[k] = src_state[k]
    result = policy.load_state_dict(sub, strict=False)
    assert not result.unexpected_keys, result.unexpected_keys
    partial = policy.load_partial(src_state)
    for k, p in policy.named_parameters():
        if k in sub:
            p.requires_grad_(not freeze)
    return load, missing, partial


def transfer_normalizer(
    src_norm: RunningNorm, src: PolicyConfig, dst: PolicyConfig, types: list[str], mode: str, freeze: bool
) -> RunningNorm:
    """The new robot's observation normaliser.

    fresh: new running statistics over every dimension (the reference). pooled: fresh global
    statistics; each loaded (type, slot)'s local statistics pooled over the source's instances
    of it, given to every new instance, and frozen while the modules are. source: pooled, and
    the source's global statistics too (the same root state): what the source policy's inputs
    look like on the new robot, for fine-tuning a whole pretrained policy; on the train robot
    itself (a new task), exactly the source's statistics."""
    norm = RunningNorm(dst.obs_dim, clip=src_norm.clip)
    if mode == "fresh":
        return norm
    if mode == "source" and same_layout(src, dst):  # a new task: the statistics it was trained with
        exact = RunningNorm.from_state_dict(src_norm.state_dict())
        exact.update_mask[:] = not freeze
        return exact
    cols = dst.structure.global_columns
    if mode == "source" and src.structure.global_dim == dst.structure.global_dim:
        norm.mean[cols], norm.var[cols] = src_norm.mean[cols], src_norm.var[cols]
        norm.count[cols] = src_norm.count[cols]
    for t in types:
        src_cols = src.structure.type_group(t).local_columns  # [M_src, S, Q]
        dst_cols = dst.structure.type_group(t).local_columns  # [M_dst, S, Q]
        for k in range(src_cols.shape[1]):
            rows = src_cols[:, k]  # [instances, Q]
            means, vars_ = src_norm.mean[rows], src_norm.var[rows]
            mean, var = means.mean(0), vars_.mean(0) + means.var(0)  # pooled moments
            count = src_norm.count[rows].mean()
            for cols in dst_cols[:, k]:
                norm.mean[cols], norm.var[cols], norm.count[cols] = mean, var, count
                norm.update_mask[cols] = not freeze
    return norm


def same_layout(src: PolicyConfig, dst: PolicyConfig) -> bool:
    """Whether the two policies read the same observation of the same modules (the train robot
    on a new task); for an MLP, which has no modules, an observation and action of the same sizes."""
    if src.partition is None or dst.partition is None:
        return (src.obs_dim, src.act_dim) == (dst.obs_dim, dst.act_dim)
    return src.structure == dst.structure and src.partition.to_dict() == dst.partition.to_dict()


def transfer(
    from_run,
    robot_path,
    task: str,
    out,
    ppo: PPOConfig,
    seed: int = 0,
    cfg: TransferConfig | None = None,
    resume: bool = False,
    show_progress: bool = True,
    env_options: dict | None = None,
) -> RunDir:
    """Transfer `from_run`'s modules (or graph policy) to the robot at `robot_path` on `task`.
    `env_options` are merged over the source run's (e.g. broken joints on the new robot)."""
    robot = load_robot(robot_path)
    src = load_run_checkpoint(from_run)  # the modules' weights are copied, no network built
    src_cfg, src_ckpt = src.policy_config, src.checkpoint
    kind = src_cfg.kind
    if kind not in ("modular", "mlp", *GRAPH_KINDS):
        raise RunError(
            f"{from_run} holds an {kind} policy; transfer needs modules "
            "(a `memo imitate` run or `memo train --policy modular`), a graph policy "
            "(`memo train --policy nervenet|metamorph`) or, to a new task, an MLP"
        )
    run = RunDir.open(out, resume)
    if resume:
        spec = RunSpec.from_dict(run.read_config())
        check_same_robot(spec, robot, run)
        spec.ppo.total_steps = max(ppo.total_steps, spec.ppo.total_steps)
        cfg = TransferConfig.from_extra(spec.extra)
    else:
        cfg = cfg or TransferConfig()
        net = NetConfig(
            hidden=src_cfg.hidden,  # the graph kinds' critic as the source's (the modular's: D x D)
            master_dim=src_cfg.master_dim,
            module_hidden=src_cfg.module_hidden,
            log_std_init=cfg.log_std,
            master_input=cfg.master_input,
            critic_input=cfg.critic_input,
        )
        spec = RunSpec(
            "transfer",
            str(robot_path),
            robot.name,
            robot_family(robot),
            task,
            kind,
            seed,
            ppo,
            net,
            new_env_options({**src.config["env_options"], **(env_options or {})}),
            {"from": str(from_run), **cfg.to_dict()},
        )
    env = make_env(robot, spec.task, spec.ppo.num_envs, spec.seed, spec.env_options)
    pcfg = policy_config(kind, env, spec.net)
    if kind == "modular":
        load, missing = shared_types(src_cfg, pcfg, cfg.train_missing)
        spec.extra.update(loaded_types=load, trained_types=missing)
        policy = build_policy(pcfg)
        load_modules(policy, src_ckpt["policy"], load, freeze=not cfg.fine_tune)
        if cfg.load_master:
            load_master_weights(policy, src_ckpt["policy"], src_cfg, pcfg)
        norm_types = load
    elif cfg.load_master:
        raise RunError(f"--load-master: a {kind} policy has no master; its whole policy is loaded already")
    else:  # the source's sizes (extra["nervenet"] / ["metamorph"]), the new robot's graph
        if kind == "mlp" and not same_layout(src_cfg, pcfg):
            raise RunError(
                f"{from_run} holds an MLP policy, which reads one robot's observation as a whole: it "
                f"transfers to a new task on {src.config.get('robot_name', 'its own robot')}, not to "
                f"{robot.name} (a new robot needs modules or a graph policy)"
            )
        pcfg.extra.update({k: v for k, v in src_cfg.extra.items() if k != "graph"})
        policy = build_policy(pcfg)
        load, missing, partial = load_groups(
            policy, src_ckpt["policy"], src_cfg, pcfg, cfg.train_missing, freeze=not cfg.fine_tune
        )
        spec.extra.update(loaded_types=load, trained_types=missing, partially_loaded=partial)
        norm_types = (
            [t for t in pcfg.partition.types if t in src_cfg.partition.types] if pcfg.partition else []
        )
    with torch.no_grad():
        policy.log_std.fill_(spec.net.log_std_init)
    policy.log_std.requires_grad_(cfg.log_std_mode == "learned")
    norm = transfer_normalizer(src.norm, src_cfg, pcfg, norm_types, cfg.normalizer, freeze=not cfg.fine_tune)
    trainer = PPO(env, policy, spec.ppo, seed=spec.seed, norm=norm)
    zero_shot = None
    if cfg.zero_shot_episodes > 0:  # before a resume loads the trained weights: the policy as loaded
        zero_norm = zero_shot_normalizer(src.norm, src_cfg, pcfg, norm_types)
        zero_shot = evaluate_zero_shot(robot, spec, policy, zero_norm, cfg.zero_shot_episodes)
    start_or_resume(run, trainer, spec, pcfg, robot, resume)
    if zero_shot is not None:
        record_zero_shot(run, zero_shot)
    run_ppo(
        run,
        trainer,
        lambda: checkpoint_state(trainer, spec, pcfg, robot),
        resume,
        f"transfer -> {robot.name}",
        show_progress,
    )
    return run


ZERO_SHOT = "zero_shot.json"


def zero_shot_normalizer(src_norm: RunningNorm, src: PolicyConfig, dst: PolicyConfig, types) -> RunningNorm:
    """What the source policy's inputs look like on the new robot (transfer_normalizer's
    "source"). A fresh normaliser would feed the pretrained networks raw observations, which is
    not the policy that was trained."""
    return transfer_normalizer(src_norm, src, dst, types, "source", freeze=True)


def evaluate_zero_shot(robot, spec: RunSpec, policy, norm: RunningNorm, episodes: int) -> dict:
    """Evaluate `policy` as loaded, deterministically, on envs of its own (the training envs
    and every random stream training draws from are untouched)."""
    from memo.ppo import evaluate

    env = make_env(robot, spec.task, min(episodes, 8), spec.seed + 104_729, spec.env_options)
    return {**evaluate(env, policy, norm, episodes, seed=spec.seed + 104_729), "step": 0}


def record_zero_shot(run: RunDir, result: dict) -> None:
    """Write run/zero_shot.json. A resumed run evaluated its zero-shot again (the same policy as
    loaded, the same episodes): if the one recorded at its start differs, the code changed since
    then (docs/RESULTS.md: 24 such runs found on 2026-12-24), so the current one is written, the
    old kept under "replaced", and a warning says so."""
    import json
    import math
    import warnings

    from memo.runs import atomic_write_text

    path = run.path / ZERO_SHOT
    old = json.loads(path.read_text()) if path.is_file() else None
    if old is not None and same_zero_shot(old, result):
        return
    if old is not None:
        old.pop("replaced", None)
        result = {**result, "replaced": old}
        warnings.warn(
            f"{path} recorded a zero-shot return of {old.get('eval_return', math.nan):.4f}; the policy "
            f"as loaded gives {result['eval_return']:.4f} with this memo (the code changed since the "
            "run began): the current one is written, the old kept under 'replaced'",
            stacklevel=2,
        )
    atomic_write_text(path, json.dumps(result, indent=2))


def same_zero_shot(old: dict, new: dict) -> bool:
    """Two zero_shot.json results of the same evaluation agree (to 1e-9: it is deterministic)."""
    keys = ("return", "eval_return", "episodes")
    return all(k in old and abs(float(old[k]) - float(new[k])) <= 1e-9 for k in keys)


def loaded_type_names(run: str | Path) -> list[str]:
    return list(RunDir.existing(run).read_config()["extra"]["loaded_types"])
