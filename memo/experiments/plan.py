"""An experiment spec at a scale -> the jobs to run: each seed's pretraining, then every transfer.

Each seed runs the whole pipeline: its own expert, its own imitation per MeMo variant, its own
RL (Modular) pretraining, then its transfers, so the spread over seeds covers every stage (not
only the last). Each job is one `memo` command, so a job can be rerun or resumed alone.

A spec with settings variants (the factorial) runs the plan once per variant; pretraining jobs
are named after a hash of their command, so a job that two variants share (the same expert)
has one name, one run directory and runs once.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path

from memo.errors import RunError
from memo.experiments.spec import (
    FINE_TUNED_EXPERT,
    PPO_PRETRAIN_MASTER_NOISE,
    PPO_PRETRAINED,
    Budget,
    ExperimentSpec,
)

IMITATION_ABLATION = {
    "memo": "none",
    "memo-no-noise": "no-noise",
    "memo-l1": "l1",
    "memo-jacobian": "jacobian",
}


@dataclass(frozen=True)
class Job:
    name: str  # unique, also the run directory relative to the experiment root
    args: tuple[str, ...]  # the `memo` subcommand and its arguments
    after: tuple[str, ...] = field(default=())  # jobs that must finish first
    method: str = ""
    seed: int | None = None
    robot: str = ""  # transfer jobs: the target's name (spec.Target.name: the robot's stem, or robot@task)
    variant: str = ""  # the spec's named settings variant ("" when the spec has none)
    home: str = ""  # the experiment root its run directory is in, when not this experiment's
    # (a pretraining shared with another experiment: spec.pretraining_from)

    def arg(self, flag: str) -> str | None:
        """The value its command gives `flag` (e.g. "--steps"), None when it gives none."""
        args = list(self.args)
        return args[args.index(flag) + 1] if flag in args and args.index(flag) + 1 < len(args) else None


def job_dir(root: Path, job: Job) -> Path:
    """The job's run directory: under its home root, else under the experiment's `root`."""
    return Path(job.home or root) / job.name


def pretraining_home(spec: ExperimentSpec, scale: str, root: Path) -> Path | None:
    """Where a spec with `pretraining_from` finds its pretraining runs: beside its own root, in
    the default layout RUNS/<experiment>/<scale>; None for a spec that pretrains its own."""
    if not spec.pretraining_experiment:
        return None
    root = Path(root).absolute()
    if (root.parent.name, root.name) != (spec.name, scale):
        raise RunError(
            f"{spec.source}: pretraining_from needs the default layout RUNS/<experiment>/<scale> to find "
            f"{spec.pretraining_experiment}'s runs beside this one's; got --root {root} (use "
            f"RUNS/{spec.name}/{scale})"
        )
    return root.parent.parent / spec.pretraining_experiment / scale


def _ppo_args(
    budget: Budget, steps: int, rollout: int, minibatches: int, settings: dict, stage: str
) -> list[str]:
    """PPO flags of a `stage` ("pretrain" or "transfer") job under the variant's settings."""
    prefix = "pretrain_" if stage == "pretrain" else ""
    args = ["--steps", str(steps), "--num-envs", str(budget.num_envs), "--num-steps", str(rollout)]
    args += ["--minibatches", str(settings[f"{prefix}minibatches"] or minibatches)]
    if (
        settings[f"{prefix}ppo"] == "old"
    ):  # lr annealed within the run, per-minibatch adv. norm, no value clip
        args += ["--lr-horizon", "0", "--adv-norm", "minibatch", "--no-value-clip"]
    if settings[f"{prefix}obs_norm_update"] == "rollout":  # "step" is the CLI's (the reference's)
        args += ["--obs-norm-update", "rollout"]
    if settings[f"{prefix}target_kl"] is not None:
        args += ["--target-kl", str(settings[f"{prefix}target_kl"])]
    return args


def _mlp_args(settings: dict) -> list[str]:
    """`memo train`'s --hidden where the variant's MLP is not the CLI's default (64,64), which
    every run whose command names none was made with."""
    return [] if settings["mlp_hidden"] == "64,64" else ["--hidden", settings["mlp_hidden"]]


def local_frame(settings: dict, task: str) -> str:
    """The variant's joint local frame: its own, else the reference's for the task's kind."""
    from memo.envs import task_defaults

    return settings["local_frame"] or task_defaults(task)["local_frame"]


def task_transfer(settings: dict, target) -> str | None:
    """How a target's modular methods transfer: None for a new robot; for a new task the
    variant's mode, else the reference's for the task's kind ("whole-policy" or "new-master")."""
    from memo.envs import task_defaults

    if target.kind != "task":
        return None
    return settings["task_transfer"] or task_defaults(target.task)["task_transfer"]


def _policy_args(settings: dict) -> list[str]:
    return ["--master-input", settings["master_input"], "--critic-input", settings["critic_input"]]


def _imitation_args(settings: dict) -> list[str]:
    return [
        "--stochastic-rollouts"
        if settings["dagger_rollouts"] == "stochastic"
        else "--deterministic-rollouts",
        "--penalty-form",
        settings["penalty_form"],
        "--clip-labels" if settings["clip_labels"] else "--raw-labels",
    ]


def _log_std_args(settings: dict) -> list[str]:
    """The transfer's action log-std: learned or fixed, from the variant's start (the CLI's -1.0)."""
    init = settings["transfer_log_std_init"]
    return [
        "--log-std-mode",
        settings["transfer_log_std"],
        *([] if init is None else ["--log-std", str(init)]),
    ]


def _transfer_args(settings: dict, method: str, whole_policy: bool) -> list[str]:
    """`memo transfer`'s flags for `method`. A graph baseline fine-tunes its whole pretrained
    policy from the statistics it was trained with (mapped onto the new robot), not from raw
    observations: its normaliser is "source" (the variant's graph_transfer_normalizer; "fresh" is
    a diagnostic). A modular method on a new task in "whole-policy"
    mode loads its master too and fine-tunes everything, with the variant's normaliser (the
    reference's fresh one: its task transfer passes no --load-ob-rms)."""
    graph = PPO_PRETRAINED.get(method, ("", False))[1]
    return [
        *_log_std_args(settings),
        "--normalizer",
        settings["graph_transfer_normalizer"] if graph else settings["transfer_normalizer"],
        *_policy_args(settings),
        *(["--fine-tune"] if graph or whole_policy else []),
        *(["--load-master"] if whole_policy and not graph else []),
    ]


def _expert_args(settings: dict) -> list[str]:
    """The expert fine-tuned on a new task: its actor loaded, a new critic and log-std, and the
    statistics it was trained with ("source", as every whole pretrained policy of a baseline:
    from fresh ones the claw-4 expert, which lifts the sphere in every zero-shot episode, returns
    -17 from its first rollout on and never lifts again)."""
    return [*_log_std_args(settings), "--normalizer", "source", "--fine-tune"]


class _Planner:
    """Collects the jobs of every variant, one job per distinct pretraining command."""

    def __init__(self, spec: ExperimentSpec, scale: str, root: Path):
        self.spec, self.budget, self.root = spec, spec.budget(scale), root
        self.hashed = bool(spec.variants)
        self.home = pretraining_home(spec, scale, root)
        self.jobs: dict[str, Job] = {}

    def add(self, name: str, args: list[str], after: tuple[str, ...] = (), **meta) -> str:
        """Add a job whose run directory is passed by `--out` last; returns its name."""
        if self.hashed and name.startswith("pretrain/"):
            digest = hashlib.sha256("\0".join(args).encode()).hexdigest()[:8]
            name = f"{name}-{digest}"
        home = self.home if self.home is not None and name.startswith("pretrain/") else None
        if name not in self.jobs:
            out = str((home or self.root) / name)
            self.jobs[name] = Job(name, (*args, "--out", out), after, home=str(home or ""), **meta)
        return name

    def _dir(self, name: str) -> Path:
        return job_dir(self.root, self.jobs[name])

    def pretrain(self, seed: int, settings: dict, variant: str) -> dict[str, str]:
        """method -> the job name of the run its transfers load (memo variants, rl-modular...)."""
        spec, b = self.spec, self.budget
        train_robot = str(spec.robot_path(spec.train_robot))
        common = ["--task", spec.task, "--seed", str(seed), "--local-frame", local_frame(settings, spec.task)]
        source_of: dict[str, str] = {}
        imitates = any(m in IMITATION_ABLATION for m in spec.methods)
        teacher = None
        if FINE_TUNED_EXPERT in spec.methods or (imitates and settings["teacher"] == "expert"):
            ppo = _ppo_args(b, b.expert_steps, b.rollout_steps, b.minibatches, settings, "pretrain")
            teacher = self.add(
                f"pretrain/seed{seed}/expert",
                ["train", train_robot, "--policy", "mlp", *ppo, *common, *_mlp_args(settings)],
            )
            source_of[FINE_TUNED_EXPERT] = teacher
        if imitates and settings["teacher"] != "expert":  # the PPO-pretrained policy imitated
            teacher = self._ppo_pretraining(settings["teacher"], seed, settings, train_robot, common, variant)
        for method in spec.methods:
            if method in IMITATION_ABLATION:
                args = [
                    "imitate",
                    "--expert",
                    str(self._dir(teacher)),
                    "--iterations",
                    str(b.imitation_iterations),
                    "--num-envs",
                    str(b.num_envs),
                    "--steps-per-iter",
                    str(b.imitation_steps),
                    "--val-episodes",
                    str(b.validation_episodes),
                    "--ablation",
                    IMITATION_ABLATION[method],
                    "--seed",
                    str(seed),
                    *_policy_args(settings),
                    *_imitation_args(settings),
                ]
                # another teacher's imitation is another run, beside the expert's in a shared home
                suffix = "" if settings["teacher"] == "expert" else f"-from-{settings['teacher']}"
                name = f"pretrain/seed{seed}/{method}{suffix}"
                source_of[method] = self.add(
                    name, args, (teacher,), method=method, seed=seed, variant=variant
                )
            elif method in PPO_PRETRAINED:  # rl-modular and the graph baselines
                source_of[method] = self._ppo_pretraining(
                    method, seed, settings, train_robot, common, variant
                )
        return source_of

    def _ppo_pretraining(
        self, method: str, seed: int, settings: dict, train_robot: str, common: list[str], variant: str
    ) -> str:
        """The PPO pretraining job of a method in PPO_PRETRAINED (rl-modular, the graph baselines)."""
        b = self.budget
        kind = PPO_PRETRAINED[method][0]
        ppo = _ppo_args(b, b.expert_steps, b.rollout_steps, b.minibatches, settings, "pretrain")
        args = ["train", train_robot, "--policy", kind, *ppo, *common]
        if kind == "modular":  # the graph policies have no master (their critic: as modular's)
            args += _policy_args(settings)
        else:  # their critic's layers: --hidden's
            args += ["--critic-input", settings["critic_input"], *_mlp_args(settings)]
        if method in PPO_PRETRAIN_MASTER_NOISE:
            args += ["--master-noise", str(PPO_PRETRAIN_MASTER_NOISE[method])]
        return self.add(f"pretrain/seed{seed}/{method}", args, method=method, seed=seed, variant=variant)

    def transfers(self, seed: int, settings: dict, variant: str, source_of: dict[str, str]) -> None:
        spec, b = self.spec, self.budget
        minibatches = b.transfer_minibatches or b.minibatches
        prefix = f"variants/{variant}/" if variant else ""
        for target in spec.targets():
            whole_policy = task_transfer(settings, target) == "whole-policy"
            # a whole policy goes on training as it was pretrained: its rollouts (the reference's
            # terrain transfer keeps --num-steps 2048), for every method of the target alike
            default_rollout = b.rollout_steps if whole_policy else b.transfer_rollout_steps or b.rollout_steps
            rollout = settings["transfer_rollout_steps"] or default_rollout
            robot_path = str(spec.robot_path(target.robot))
            broken = ["--broken-joints", ",".join(target.broken_joints)] if target.broken_joints else []
            for method in spec.methods:
                ppo = _ppo_args(b, b.transfer_steps, rollout, minibatches, settings, "transfer")
                common = ["--task", target.task, *ppo, "--seed", str(seed), *broken]
                if method == "rl-mlp":
                    args = [
                        "train",
                        robot_path,
                        "--policy",
                        "mlp",
                        *common,
                        "--local-frame",
                        local_frame(settings, target.task),
                        *_mlp_args(settings),
                    ]
                    after: tuple[str, ...] = ()
                else:
                    src = str(self._dir(source_of[method]))
                    if method == FINE_TUNED_EXPERT:
                        how = _expert_args(settings)
                    else:
                        how = _transfer_args(settings, method, whole_policy)
                    args = ["transfer", "--from", src, "--to", robot_path, *common, *how]
                    after = (source_of[method],)
                name = f"{prefix}transfer/{target.name}/{method}/seed{seed}"
                self.add(name, args, after, method=method, seed=seed, robot=target.name, variant=variant)


def plan(spec: ExperimentSpec, scale: str, root: Path) -> list[Job]:
    """All jobs, dependencies before dependants."""
    planner = _Planner(spec, scale, root)
    for variant, settings in spec.settings_by_variant().items():
        resolved = settings.resolved()
        for seed in spec.seeds:
            source_of = planner.pretrain(seed, resolved, variant)
            planner.transfers(seed, resolved, variant, source_of)
    return list(planner.jobs.values())


def select_methods(jobs: list[Job], methods: list[str] | tuple[str, ...] | None) -> list[Job]:
    """The jobs of `methods` and the jobs they need (an expert, a pretraining, a shared one),
    in plan order; all of `jobs` when `methods` is None. `memo experiment run --methods`: a
    spec's main comparison now, its costlier baselines by a later run without the filter (the
    runs already done are reused)."""
    if methods is None:
        return jobs
    by_name = {j.name: j for j in jobs}
    keep: set[str] = set()
    stack = [j.name for j in jobs if j.method in methods]
    while stack:
        name = stack.pop()
        if name not in keep:
            keep.add(name)
            stack += by_name[name].after
    return [j for j in jobs if j.name in keep]
