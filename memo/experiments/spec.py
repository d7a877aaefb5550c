"""Experiment specs: which robots, task, methods, seeds and budgets, at named scales."""

from __future__ import annotations

import difflib
import re
import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

from memo.errors import RunError
from morphogen.errors import SpecError
from morphogen.spec.loader import unknown_key_message
from morphogen.spec.safe_yaml import read_yaml

Method = Literal[
    "memo",
    "memo-no-noise",
    "memo-l1",
    "memo-jacobian",
    "rl-mlp",
    "expert-fine-tune",
    "rl-modular",
    "rl-modular-noise",
    "nervenet",
    "metamorph",
]
BASELINES: tuple[str, ...] = ("rl-mlp", "expert-fine-tune", "rl-modular", "nervenet", "metamorph")
# MeMo with one part changed (docs/MEMO.md, the paper's ablations): no noise in imitation, an L1
# or a Jacobian penalty on the master signal instead of noise, noise during RL instead of IL.
ABLATIONS: tuple[str, ...] = ("memo-no-noise", "memo-l1", "memo-jacobian", "rl-modular-noise")
# The seed's expert (the plain MLP MeMo imitates), loaded whole and fine-tuned on a new task
# (`memo transfer --fine-tune` of its run; the reference's non-modular branch of train_rl.py):
# the baseline a user has for free on a new task. An MLP reads one robot: task targets only.
FINE_TUNED_EXPERT = "expert-fine-tune"
# Methods pretrained by PPO on the train robot (`memo train --policy <kind>`) and transferred
# with `memo transfer`: method -> (policy kind, fine-tune the loaded weights on the target).
# The graph baselines (docs/BASELINES.md) fine-tune everything they load: nothing of theirs is
# new on the target but the critic, so a frozen transfer would train only the critic.
PPO_PRETRAINED: dict[str, tuple[str, bool]] = {
    "rl-modular": ("modular", False),
    "rl-modular-noise": ("modular", False),
    "nervenet": ("nervenet", True),
    "metamorph": ("metamorph", True),
}
# The std of the noise PPO puts on the master output when it pretrains the method (`memo train
# --master-noise`): the ablation "noise injected during RL instead of IL", at imitation's
# noise_std. Its transfer is RL (Modular)'s: a new master, trained without noise.
PPO_PRETRAIN_MASTER_NOISE: dict[str, float] = {"rl-modular-noise": 1.0}
SCALES = ("smoke", "cpu", "paper")


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Budget(_Strict):
    """Budgets of one scale. Steps are environment steps summed over the batched envs."""

    expert_steps: int = Field(gt=0, description="PPO steps for the expert and for RL (Modular) pretraining")
    imitation_iterations: int = Field(gt=0, description="DAgger iterations")
    transfer_steps: int = Field(gt=0, description="PPO steps on each transfer robot, every method")
    num_envs: int = Field(8, gt=0, le=256)
    rollout_steps: int = Field(256, gt=0, description="steps per env per PPO rollout")
    transfer_rollout_steps: int | None = Field(None, gt=0, description="defaults to rollout_steps")
    minibatches: int = Field(32, gt=0, description="PPO minibatches per epoch (paper: 32)")
    transfer_minibatches: int | None = Field(None, gt=0, description="defaults to minibatches")
    imitation_steps: int = Field(256, gt=0, description="steps per env per DAgger iteration")
    validation_episodes: int = Field(50, gt=0, description="held-out expert episodes for model selection")


class Settings(_Strict):
    """How each stage runs, one field per choice where the reference code and this project's
    earlier implementation differ (docs/RESULTS.md, "MeMo as its authors built it"). Defaults
    are the reference's; `preset: old` starts every field from the earlier implementation."""

    preset: Literal["reference", "old"] = "reference"
    master_input: Literal["full", "global"] | None = None  # what the modular master reads
    critic_input: Literal["full", "global"] | None = None  # what the modular critic reads
    # joint local obs frame; the reference's (its value None) is the task's: rest for grasping,
    # module for locomotion (memo.envs.TASK_DEFAULTS)
    local_frame: Literal["module", "module-relative", "root", "rest"] | None = None
    transfer_log_std: Literal["learned", "fixed"] | None = None
    # the transfer's initial action log-std; the reference's (None) is the CLI's -1.0
    transfer_log_std_init: float | None = None
    # MeMo's and RL (Modular)'s transfer normaliser (memo transfer --normalizer): "fresh" (the
    # reference's), "pooled" (the source's module statistics, frozen with the modules) or
    # "source" (pooled and the source's global statistics; on a new task on the train robot,
    # exactly the statistics the policy was trained with, as the graph baselines fine-tune)
    transfer_normalizer: Literal["fresh", "pooled", "source"] | None = None
    # the graph baselines' (NerveNet, MetaMorph) fine-tuning normaliser: "source" (the statistics
    # the whole pretrained policy was trained with, mapped onto the target: docs/BASELINES.md) or
    # "fresh" (new statistics, as the reference code's transfer starts every run: a diagnostic)
    graph_transfer_normalizer: Literal["source", "fresh"] | None = None
    # how MeMo and RL (Modular) transfer to a new task on the train robot: "whole-policy" (the
    # pretrained master too, every weight fine-tuned, the pretraining's rollouts) or "new-master"
    # (as to a new robot); the reference's (None) is the task's: whole-policy for locomotion,
    # new-master for grasping (memo.envs.TASK_DEFAULTS)
    task_transfer: Literal["whole-policy", "new-master"] | None = None
    # PPO of the transfer stage (transfers, RL (MLP) on the new robot) and of the pretraining
    # (expert, RL (Modular)): "reference" = lr decayed over 8M steps, value clipping, advantages
    # normalised over the rollout; "old" = lr annealed within the run, none, per minibatch.
    ppo: Literal["reference", "old"] | None = None
    pretrain_ppo: Literal["reference", "old"] | None = None
    # when the observation statistics take in new observations (PPOConfig.obs_norm_update), in the
    # transfer stage and in the pretraining: "step" as the reference's VecNormalize, or "rollout"
    obs_norm_update: Literal["step", "rollout"] | None = None
    pretrain_obs_norm_update: Literal["step", "rollout"] | None = None
    # PPO's early stop (memo train / transfer --target-kl), in the transfer stage and in the
    # pretraining: None, every epoch runs (the reference's)
    target_kl: float | None = Field(None, gt=0, allow_inf_nan=False)
    pretrain_target_kl: float | None = Field(None, gt=0, allow_inf_nan=False)
    minibatches: int | None = Field(None, gt=0, description="overrides the scale's, transfer stage")
    pretrain_minibatches: int | None = Field(None, gt=0, description="overrides the scale's, pretraining")
    transfer_rollout_steps: int | None = Field(None, gt=0, description="overrides the scale's")
    dagger_rollouts: Literal["deterministic", "stochastic"] | None = None
    penalty_form: Literal["reference", "per_module"] | None = None
    clip_labels: bool | None = None
    # the MLP's layers (`memo train --hidden`): widths such as "64,64" (the default) or "reference"
    # (the reference's expert, obs -> D -> L x D; docs/MEMO.md item 12: not the default, measured)
    mlp_hidden: str | None = Field(None, pattern=r"^(reference|\d+(,\d+)*)$")
    # what MeMo's imitation (and its ablations') imitates: the MLP expert (the reference's) or
    # RL (Modular)'s PPO-pretrained policy, the same budget; docs/RESULTS.md, the terrains
    teacher: Literal["expert", "rl-modular"] | None = None

    def resolved(self) -> dict:
        """Every field with its value: given, else the preset's."""
        base = OLD_SETTINGS if self.preset == "old" else REFERENCE_SETTINGS
        given = {k: v for k, v in self.model_dump().items() if v is not None and k != "preset"}
        return {**base, **given}


REFERENCE_SETTINGS = {
    "master_input": "full",
    "critic_input": "full",
    "local_frame": None,  # the task's (plan.local_frame)
    "transfer_log_std": "learned",
    "transfer_log_std_init": None,
    "transfer_normalizer": "fresh",
    "graph_transfer_normalizer": "source",
    "task_transfer": None,  # the task's (plan.task_transfer)
    "ppo": "reference",
    "pretrain_ppo": "reference",
    "obs_norm_update": "step",
    "pretrain_obs_norm_update": "step",
    "target_kl": None,
    "pretrain_target_kl": None,
    "minibatches": None,
    "pretrain_minibatches": None,
    "transfer_rollout_steps": None,
    "dagger_rollouts": "deterministic",
    "penalty_form": "reference",
    "clip_labels": False,
    # not the reference's ("reference"): at the cpu scale's rollouts its expert stalls (item 12)
    "mlp_hidden": "64,64",
    "teacher": "expert",
}
OLD_SETTINGS = {
    **REFERENCE_SETTINGS,
    "master_input": "global",
    "critic_input": "global",
    "local_frame": "root",
    "transfer_log_std": "fixed",
    "transfer_normalizer": "pooled",
    "task_transfer": "new-master",
    "ppo": "old",
    "pretrain_ppo": "old",
    "obs_norm_update": "rollout",
    "pretrain_obs_norm_update": "rollout",
    "minibatches": 4,  # the earlier cpu scale's
    "pretrain_minibatches": 4,
    "dagger_rollouts": "stochastic",
    "penalty_form": "per_module",
    "clip_labels": True,
    "mlp_hidden": "64,64",
}


class TransferRobot(_Strict):
    """A transfer robot given as a mapping: the robot, the name its runs go under, and the
    joints broken on it (the paper's 12-leg centipede with 7 joints broken)."""

    robot: str
    name: str | None = Field(None, pattern=r"^[a-z0-9][a-z0-9_.-]*$", description="default: the file's stem")
    broken_joints: tuple[str, ...] = Field((), description="actuated joint names whose motor has no effect")


@dataclass(frozen=True)
class Target:
    """Where one set of transfer runs goes: a robot (path relative to the spec) on a task, with
    the env options that differ from the defaults. `name` is its run folder under transfer/."""

    name: str
    robot: str
    task: str
    broken_joints: tuple[str, ...] = ()
    kind: str = "structure"  # structure (a new robot) | task (the train robot on a new task)


class ExperimentSpec(_Strict):
    name: str = Field(pattern=r"^[a-z0-9][a-z0-9_.-]*$")
    train_robot: str
    # Task transfer: the train robot on each of these tasks (built-in names or task files).
    transfer_tasks: tuple[str, ...] = ()
    # Structure transfer: each robot on the spec's task.
    transfer_robots: tuple[str | TransferRobot, ...] = Field((), validate_default=True)
    task: str
    methods: tuple[Method, ...] = Field(min_length=1)
    seeds: tuple[int, ...] = Field(min_length=1)
    scales: dict[Literal["smoke", "cpu", "paper"], Budget]
    settings: Settings = Settings()  # every job's, unless variants are given
    # Named settings, each a whole run of the plan (the factorial of docs/RESULTS.md); jobs
    # that come out the same in two variants (an expert both use) run once.
    variants: dict[str, Settings] = Field(default_factory=dict)
    # Reuse another experiment's pretraining (a spec file, relative to this one): the expert,
    # imitations and baselines' pretraining runs are that experiment's, in its root beside
    # this one's (RUNS/<its name>/<scale>); pretrained once, transferred to many targets.
    pretraining_from: str | None = None
    source: str = ""  # the file this spec was read from; robot paths are relative to it
    pretraining_experiment: str = ""  # set by load_experiment: pretraining_from's experiment name

    @field_validator("transfer_robots")
    @classmethod
    def _some_target(cls, robots: tuple, info: ValidationInfo) -> tuple:
        if not robots and not info.data.get("transfer_tasks"):
            raise ValueError(
                "no transfer target: give transfer_robots (new robots), transfer_tasks (new tasks), or both"
            )
        return robots

    @model_validator(mode="after")
    def _check(self) -> ExperimentSpec:
        names = [t.name for t in self.targets()]
        repeated = sorted({n for n in names if names.count(n) > 1})
        if repeated:
            raise ValueError(
                f"transfer targets {repeated} appear twice; give each transfer robot a distinct `name:`"
            )
        if len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"seeds must be distinct, got {list(self.seeds)}")
        if len(set(self.methods)) != len(self.methods):
            raise ValueError(f"methods must be distinct, got {list(self.methods)}")
        if FINE_TUNED_EXPERT in self.methods and self.transfer_robots:
            raise ValueError(
                f"method {FINE_TUNED_EXPERT} fine-tunes the expert, an MLP over one robot's observation, "
                "on a new task of that robot; this spec has transfer_robots (new robots) too: drop the "
                "method, or put the robots in a spec of their own"
            )
        for name in self.variants:
            if not name or "/" in name or name.startswith("."):
                raise ValueError(f"variant names must be plain directory names, got {name!r}")
        return self

    def targets(self) -> list[Target]:
        """Every transfer target: the transfer robots on the task, then the train robot on each
        transfer task (named `<robot>@<task>`)."""
        out = []
        for entry in self.transfer_robots:
            robot = TransferRobot(robot=entry) if isinstance(entry, str) else entry
            name = robot.name or Path(robot.robot).stem
            out.append(Target(name, robot.robot, self.task, robot.broken_joints))
        train = Path(self.train_robot).stem
        for task in self.transfer_tasks:
            out.append(Target(f"{train}@{Path(task).stem}", self.train_robot, task, kind="task"))
        return out

    def target(self, name: str) -> Target | None:
        """The transfer target named `name` (a run folder under transfer/), None if none is."""
        return next((t for t in self.targets() if t.name == name), None)

    def settings_by_variant(self) -> dict[str, Settings]:
        """{"": settings} for a spec without variants, else the variants."""
        return dict(self.variants) if self.variants else {"": self.settings}

    def budget(self, scale: str) -> Budget:
        if scale not in self.scales:
            raise RunError(
                f"{self.source}: scales: no scale {scale!r}; this spec defines {sorted(self.scales)}"
            )
        return self.scales[scale]

    def robot_path(self, path: str) -> Path:
        base = Path(self.source).parent if self.source else Path.cwd()
        return (base / path).resolve()


def load_experiment(path: str | Path) -> ExperimentSpec:
    """Read an experiment YAML; one RunError naming the file and every bad field."""
    path = Path(path)
    if not path.exists():
        raise RunError(f"{path}: experiment spec not found")
    try:  # within morphogen's limits: size, depth, no anchors or aliases, finite numbers
        data = read_yaml(path, "experiment spec")
    except SpecError as err:
        raise RunError(str(err)) from None
    if not isinstance(data, dict):
        raise RunError(f"{path}: must be a YAML mapping")
    reserved = sorted(LOADER_FIELDS & set(data))
    if reserved:
        raise RunError(f"{path}: {', '.join(reserved)}: set by the loader, not a field of the spec file")
    try:
        spec = ExperimentSpec.model_validate({**data, "source": str(path)})
    except ValidationError as err:
        raise RunError("\n".join(validation_lines(path, err))) from None
    for robot in (spec.train_robot, *(t.robot for t in spec.targets())):
        where = spec.robot_path(robot)
        if not (where.is_file() or (where / "partition.json").is_file()):  # a YAML, or an import folder
            raise RunError(
                f"{path}: robot {robot!r} not found: neither a file nor a `morphogen import` folder "
                "(paths are relative to the spec file)"
            )
    spec = spec.model_copy(
        update={
            "task": _task_resolved(spec, spec.task, path, "task"),
            "transfer_tasks": tuple(
                _task_resolved(spec, t, path, f"transfer_tasks.{i}")
                for i, t in enumerate(spec.transfer_tasks)
            ),
        }
    )
    _check_broken_joints(spec, path)
    if spec.pretraining_from is not None:
        spec = spec.model_copy(update={"pretraining_experiment": _pretraining_source(spec, path).name})
    return spec


LOADER_FIELDS = {"source", "pretraining_experiment"}  # set by load_experiment, refused in a file


def validation_lines(path: Path, err: ValidationError) -> list[str]:
    """One 'file: field: what is wrong' line per error, unknown keys first (a misspelt field is
    usually why another one is missing), each with a close allowed name, the value given and
    what a list field wants."""
    # a mapping where a union also takes a string (transfer_robots: path | {robot: ...}): the
    # string alternative's complaint says nothing the mapping's own errors do not
    errors = [
        e for e in err.errors() if not (e["type"] == "string_type" and isinstance(e.get("input"), dict))
    ]
    errors.sort(key=lambda e: e["type"] != "extra_forbidden")
    return [f"{path}: {'.'.join(_shown_loc(e['loc']))}: {_problem(e)}" for e in errors]


def _shown_loc(loc: tuple) -> tuple[str, ...]:
    """An error's path without pydantic's union-member labels (transfer_robots.0.TransferRobot.x
    -> transfer_robots.0.x)."""
    shown: list[str] = []
    annotation: object = ExperimentSpec
    for part in map(str, loc):
        member = [o for o in _options(annotation) if getattr(o, "__name__", None) == part]
        if member and len(_options(annotation)) > 1:
            annotation = member[0]
            continue
        shown.append(part)
        annotation = _step(annotation, part)
    return tuple(shown)


def _problem(error: dict) -> str:
    loc = _shown_loc(error["loc"])
    if error["type"] == "extra_forbidden":
        allowed = set(_fields_at(ExperimentSpec, loc[:-1])) - LOADER_FIELDS
        return unknown_key_message(loc[-1], allowed) if allowed else "unknown key"
    message = error["msg"].removeprefix("Value error, ")
    if error["type"] in ("tuple_type", "list_type"):
        message = "must be a list, e.g. [0, 1, 2], or one item per line starting with '- '"
    if error["type"] != "missing" and isinstance(error.get("input"), (str, int, float, bool, type(None))):
        message += f" (got {error['input']!r})"
    if error["type"] == "literal_error" and isinstance(error.get("input"), str):
        choices = re.findall(r"'([^']*)'", str(error.get("ctx", {}).get("expected", "")))
        close = difflib.get_close_matches(error["input"], choices, n=1)
        message += f"; did you mean '{close[0]}'?" if close else ""
    return message


def _fields_at(model: type[BaseModel], loc: tuple[str, ...]) -> list[str]:
    """The field names of the spec class a key path leads to (through tuples, dicts and unions:
    scales.smoke -> Budget's), or [] when it leads to no class."""
    annotation: object = model
    for part in loc:
        annotation = _step(annotation, part)
        if annotation is None:
            return []
    classes = _classes_in(annotation)
    return list(classes[0].model_fields) if classes else []


def _step(annotation: object, part: str) -> object | None:
    """The annotation one key below `annotation`: a class's field, a dict's value, a tuple's item."""
    for option in _options(annotation):
        origin = typing.get_origin(option)
        if isinstance(option, type) and issubclass(option, BaseModel) and part in option.model_fields:
            return option.model_fields[part].annotation
        if origin is dict:
            return typing.get_args(option)[1]
        if origin in (tuple, list) and part.isdigit():
            return typing.get_args(option)[0]
    return None


def _options(annotation: object) -> list:
    """The alternatives of a union (`str | TransferRobot`), else the annotation itself."""
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        return list(typing.get_args(annotation))
    return [annotation]


def _classes_in(annotation: object) -> list[type[BaseModel]]:
    return [o for o in _options(annotation) if isinstance(o, type) and issubclass(o, BaseModel)]


# The budget fields that pretraining jobs read: equal in two specs that share their pretraining.
PRETRAIN_BUDGET = (
    "expert_steps",
    "imitation_iterations",
    "num_envs",
    "rollout_steps",
    "minibatches",
    "imitation_steps",
    "validation_episodes",
)


# Settings that only the transfer stage reads: two specs that differ in them alone pretrain alike.
TRANSFER_ONLY_SETTINGS = (
    "transfer_log_std",
    "transfer_log_std_init",
    "transfer_normalizer",
    "graph_transfer_normalizer",
    "task_transfer",
    "ppo",
    "obs_norm_update",
    "target_kl",
    "minibatches",
    "transfer_rollout_steps",
)


# Settings whose pretraining jobs are named apart (plan: "memo-from-rl-modular"): two specs that
# differ in them alone share the pretraining they have in common.
NAMED_APART_SETTINGS = ("teacher",)


def pretraining_settings(settings: Settings) -> dict:
    """The resolved settings that the pretraining jobs read."""
    return {k: v for k, v in settings.resolved().items() if k not in TRANSFER_ONLY_SETTINGS}


def shared_pretraining_settings(settings: Settings) -> dict:
    """The pretraining settings two specs must agree on to share a pretraining home."""
    return {k: v for k, v in pretraining_settings(settings).items() if k not in NAMED_APART_SETTINGS}


def _pretraining_source(spec: ExperimentSpec, path: Path) -> ExperimentSpec:
    """The experiment whose pretraining `spec` reuses, checked to pretrain exactly as `spec`
    would: same train robot, task and pretraining settings (the transfer stage's may differ),
    and at every scale of `spec` the same budgets."""
    where = spec.robot_path(spec.pretraining_from)
    other = load_experiment(where)
    field = f"{path}: pretraining_from"
    if other.pretraining_from is not None:
        raise RunError(f"{field}: {where} itself reuses {other.pretraining_from}; name that spec instead")
    if spec.variants or other.variants:
        raise RunError(f"{field}: specs with settings variants cannot share their pretraining")
    differ = [
        name
        for name, mine, theirs in [
            ("train_robot", spec.robot_path(spec.train_robot), other.robot_path(other.train_robot)),
            ("task", spec.task, other.task),
            (
                "settings",
                shared_pretraining_settings(spec.settings),
                shared_pretraining_settings(other.settings),
            ),
        ]
        if mine != theirs
    ]
    for scale, budget in spec.scales.items():
        theirs = other.scales.get(scale)
        if theirs is None:
            differ.append(f"scales.{scale} (not in {where})")
            continue
        differ += [f"scales.{scale}.{k}" for k in PRETRAIN_BUDGET if getattr(budget, k) != getattr(theirs, k)]
    if differ:
        raise RunError(
            f"{field}: {where} pretrains differently ({', '.join(differ)}); make them equal, or drop "
            "pretraining_from to pretrain this experiment's own"
        )
    return other


def _task_resolved(spec: ExperimentSpec, task: str, path: Path, field: str) -> str:
    """A task given as a YAML file (not a built-in name) is relative to the spec file, like the
    robots: the jobs get its absolute path, whatever their working directory."""
    from morphogen.tasks.config import TASKS

    if task in TASKS:
        return task
    task_file = spec.robot_path(task)
    if not task_file.is_file():
        raise RunError(
            f"{path}: {field}: {task!r} is neither a built-in task ({', '.join(TASKS)}) nor a task "
            "file (paths are relative to the spec file)"
        )
    return str(task_file)


def check_robots(specs: list[ExperimentSpec]) -> None:
    """Build every robot the specs' jobs will build (each train robot and transfer robot, as
    `memo train` and `memo transfer` load them), before any job runs: a typo in a transfer
    robot's file would otherwise surface only after the whole pretraining. One RunError naming
    each spec field whose robot does not build, and why."""
    from memo.envs import load_robot

    problems, built = [], {}
    for spec in specs:
        fields = [("train_robot", spec.train_robot)]
        fields += [(f"transfer_robots.{i}", _robot_of(entry)) for i, entry in enumerate(spec.transfer_robots)]
        for field, robot in fields:
            where = spec.robot_path(robot)
            if where not in built:
                try:
                    load_robot(where)
                    built[where] = ""
                except RunError as err:
                    built[where] = str(err)
            if built[where]:
                problems.append(f"{spec.source}: {field}: {robot!r} does not build, so every job on it would fail:\n"
                                f"  {built[where]}")  # fmt: skip
    if problems:
        raise RunError("\n".join(problems))


def _robot_of(entry) -> str:
    """A transfer_robots entry's robot path (a plain path, or a mapping with `robot:`)."""
    return entry if isinstance(entry, str) else entry.robot


def _check_broken_joints(spec: ExperimentSpec, path: Path) -> None:
    """Broken joints must be actuated joints of their robot: checked here, before any job runs
    (each would fail at its start), by building the robot."""
    from memo.envs import load_robot

    for i, entry in enumerate(spec.transfer_robots):
        if isinstance(entry, str) or not entry.broken_joints:
            continue
        joints = load_robot(spec.robot_path(entry.robot)).partition.joints
        unknown = [j for j in entry.broken_joints if j not in joints]
        if unknown:
            raise RunError(
                f"{path}: transfer_robots.{i}.broken_joints: {unknown} are not actuated joints of "
                f"{entry.robot}; its joints: {', '.join(joints)}"
            )
        if len(set(entry.broken_joints)) != len(entry.broken_joints):
            raise RunError(f"{path}: transfer_robots.{i}.broken_joints: a joint is named twice")
