"""Experiment specs: which robots, task, methods, seeds and budgets, at named scales."""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from memo.errors import RunError
from morphogen.errors import SpecError
from morphogen.spec.safe_yaml import read_yaml

Method = Literal[
    "memo",
    "memo-no-noise",
    "memo-l1",
    "memo-jacobian",
    "rl-mlp",
    "rl-modular",
    "rl-modular-noise",
    "nervenet",
    "metamorph",
]
BASELINES: tuple[str, ...] = ("rl-mlp", "rl-modular", "nervenet", "metamorph")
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
    local_frame: Literal["module", "root"] | None = None  # joint local obs frame
    transfer_log_std: Literal["learned", "fixed"] | None = None
    transfer_normalizer: Literal["fresh", "pooled"] | None = None
    # PPO of the transfer stage (transfers, RL (MLP) on the new robot) and of the pretraining
    # (expert, RL (Modular)): "reference" = lr decayed over 8M steps, value clipping, advantages
    # normalised over the rollout; "old" = lr annealed within the run, none, per minibatch.
    ppo: Literal["reference", "old"] | None = None
    pretrain_ppo: Literal["reference", "old"] | None = None
    minibatches: int | None = Field(None, gt=0, description="overrides the scale's, transfer stage")
    pretrain_minibatches: int | None = Field(None, gt=0, description="overrides the scale's, pretraining")
    transfer_rollout_steps: int | None = Field(None, gt=0, description="overrides the scale's")
    dagger_rollouts: Literal["deterministic", "stochastic"] | None = None
    penalty_form: Literal["reference", "per_module"] | None = None
    clip_labels: bool | None = None

    def resolved(self) -> dict:
        """Every field with its value: given, else the preset's."""
        base = OLD_SETTINGS if self.preset == "old" else REFERENCE_SETTINGS
        given = {k: v for k, v in self.model_dump().items() if v is not None and k != "preset"}
        return {**base, **given}


REFERENCE_SETTINGS = {
    "master_input": "full",
    "critic_input": "full",
    "local_frame": "module",
    "transfer_log_std": "learned",
    "transfer_normalizer": "fresh",
    "ppo": "reference",
    "pretrain_ppo": "reference",
    "minibatches": None,
    "pretrain_minibatches": None,
    "transfer_rollout_steps": None,
    "dagger_rollouts": "deterministic",
    "penalty_form": "reference",
    "clip_labels": False,
}
OLD_SETTINGS = {
    **REFERENCE_SETTINGS,
    "master_input": "global",
    "critic_input": "global",
    "local_frame": "root",
    "transfer_log_std": "fixed",
    "transfer_normalizer": "pooled",
    "ppo": "old",
    "pretrain_ppo": "old",
    "minibatches": 4,  # the earlier cpu scale's
    "pretrain_minibatches": 4,
    "dagger_rollouts": "stochastic",
    "penalty_form": "per_module",
    "clip_labels": True,
}


class ExperimentSpec(_Strict):
    name: str = Field(pattern=r"^[a-z0-9][a-z0-9_.-]*$")
    train_robot: str
    transfer_robots: tuple[str, ...] = Field(min_length=1)
    task: str
    methods: tuple[Method, ...] = Field(min_length=1)
    seeds: tuple[int, ...] = Field(min_length=1)
    scales: dict[Literal["smoke", "cpu", "paper"], Budget]
    settings: Settings = Settings()  # every job's, unless variants are given
    # Named settings, each a whole run of the plan (the factorial of docs/RESULTS.md); jobs
    # that come out the same in two variants (an expert both use) run once.
    variants: dict[str, Settings] = Field(default_factory=dict)
    source: str = ""  # the file this spec was read from; robot paths are relative to it

    @model_validator(mode="after")
    def _check(self) -> ExperimentSpec:
        if len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"seeds must be distinct, got {list(self.seeds)}")
        if len(set(self.methods)) != len(self.methods):
            raise ValueError(f"methods must be distinct, got {list(self.methods)}")
        for name in self.variants:
            if not name or "/" in name or name.startswith("."):
                raise ValueError(f"variant names must be plain directory names, got {name!r}")
        return self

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
    try:
        spec = ExperimentSpec.model_validate({**data, "source": str(path)})
    except ValidationError as err:
        lines = [f"{path}: {'.'.join(map(str, e['loc']))}: {e['msg']}" for e in err.errors()]
        raise RunError("\n".join(lines)) from None
    for robot in (spec.train_robot, *spec.transfer_robots):
        where = spec.robot_path(robot)
        if not (where.is_file() or (where / "partition.json").is_file()):  # a YAML, or an import folder
            raise RunError(
                f"{path}: robot {robot!r} not found: neither a file nor a `morphogen import` folder "
                "(paths are relative to the spec file)"
            )
    return _task_file_resolved(spec, path)


def _task_file_resolved(spec: ExperimentSpec, path: Path) -> ExperimentSpec:
    """A task given as a YAML file (not a built-in name) is relative to the spec file, like the
    robots: the jobs get its absolute path, whatever their working directory."""
    from morphogen.tasks.config import TASKS

    if spec.task in TASKS:
        return spec
    task_file = spec.robot_path(spec.task)
    if not task_file.is_file():
        raise RunError(
            f"{path}: task: {spec.task!r} is neither a built-in task ({', '.join(TASKS)}) nor a task "
            "file (paths are relative to the spec file)"
        )
    return spec.model_copy(update={"task": str(task_file)})
