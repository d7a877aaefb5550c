"""A stage's run lifecycle, shared by train, transfer and imitate: what was asked (`RunSpec`,
saved as config.yaml), the checks that a run, a checkpoint and a robot belong together, a
fresh start or a resume, the PPO loop with its metrics and checkpoints, and loading the
policy a run holds."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

from memo.envs import load_robot, robot_family
from memo.errors import RunError
from memo.networks import NetConfig, PolicyConfig, build_policy
from memo.normalize import RunningNorm
from memo.ppo import PPO, PPOConfig
from memo.progress import Progress
from memo.runs.files import Metrics, RunDir, global_rng_states, read_checkpoint, restore_global_rng_states


@dataclass
class RunSpec:
    """What a PPO stage (train, transfer) was asked to do: saved as config.yaml."""

    stage: str  # "train" | "transfer"
    robot: str  # path of the robot YAML
    robot_name: str
    family: str  # spec.kind: centipede | worm | hybrid | claw
    task: str
    policy: str  # mlp | modular
    seed: int
    ppo: PPOConfig
    net: NetConfig = field(default_factory=NetConfig)
    env_options: dict[str, Any] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict:
        d = asdict(self)
        d["net"] = self.net.to_dict()
        return d

    @classmethod
    def from_dict(cls, d: dict) -> RunSpec:
        d = dict(d)
        d["ppo"] = PPOConfig.from_dict(d["ppo"])
        d["net"] = NetConfig.from_dict(d["net"])
        return cls(**d)


# -- checks: one place that says whether a run, a checkpoint and a robot belong together -------
def check_robot(robot, stored_partition: dict | None, where: str) -> None:
    """RunError unless `robot` (a BuiltRobot) has the partition stored by `where` (a run or a
    checkpoint; None: nothing stored, nothing to contradict)."""
    from morphogen.partition import Partition

    if stored_partition is not None and not robot.partition.matches(Partition.from_dict(stored_partition)):
        name = stored_partition.get("robot", "?")
        raise RunError(
            f"{where} was made with robot {name}; {robot.name}'s partition is not that robot's "
            "(pass the robot file it was made with)"
        )


def check_same_robot(spec: RunSpec, robot, run: RunDir) -> None:
    """--resume must be given the robot the run was started with."""
    if robot_family(robot) != spec.family:
        raise RunError(
            f"{run.path} is a {spec.family} run ({spec.robot_name}); {robot.name} is a {robot_family(robot)}"
        )
    check_robot(robot, run.partition_dict(), str(run.path))


def check_checkpoint(ckpt: dict, robot, pcfg: PolicyConfig, path: Path) -> None:
    """A checkpoint about to be resumed is of this robot and this network."""
    check_robot(robot, ckpt["robot"]["partition"], str(path))
    if ckpt["policy_config"]["obs_dim"] != pcfg.obs_dim or ckpt["policy_config"]["act_dim"] != pcfg.act_dim:
        raise RunError(f"{path}: checkpoint network sizes do not match this robot/task")


def robot_record(robot) -> dict:
    """What a checkpoint says about its robot."""
    return {"name": robot.name, "family": robot_family(robot), "partition": robot.partition.to_dict()}


# -- the PPO stages' lifecycle -------------------------------------------------------------------
def checkpoint_state(trainer: PPO, spec: RunSpec, pcfg: PolicyConfig, robot) -> dict:
    return {
        **trainer.state_dict(),
        "policy_config": pcfg.to_dict(),
        "robot": robot_record(robot),
        "task": spec.task,
        "run": spec.to_dict(),
        "global_rng": global_rng_states(),
    }


def start_or_resume(
    run: RunDir, trainer: PPO, spec: RunSpec, pcfg: PolicyConfig, robot, resume: bool
) -> None:
    """Resume: restore the trainer from the run's checkpoint, after checking it is this robot's.
    Fresh start (every input has been checked by now): create the run, write its config and robot."""
    if resume:
        ckpt = run.load_checkpoint()
        check_checkpoint(ckpt, robot, pcfg, run.latest)
        trainer.load_state_dict(ckpt)
        restore_global_rng_states(ckpt["global_rng"])
    else:
        run.create()
        run.write_config(spec.to_dict())
        run.write_robot(robot)


def run_ppo(
    run: RunDir, trainer: PPO, state_fn, resume: bool, label: str, show_progress: bool = True
) -> dict:
    """Iterate until the budget is spent: one metrics row and one latest.pt per update.

    Milestones at every 10% of the run. Returns the last metrics row.
    """
    cfg = trainer.cfg
    metrics = Metrics(run, resume_from_update=trainer.update_idx if resume else None)
    row: dict = {}
    try:
        with Progress(label, total=cfg.total_steps, done=trainer.global_step, enabled=show_progress) as bar:
            while trainer.update_idx < cfg.num_updates:
                row = one_update(run, trainer, metrics, state_fn)
                bar.update(trainer.global_step, row)
    finally:
        metrics.close()
    return row


def one_update(run: RunDir, trainer: PPO, metrics: Metrics, state_fn) -> dict:
    """One pass of `run_ppo`'s loop (what benchmarks/train_speed.py times): collect + update,
    the metrics row (CSV + TensorBoard), latest.pt, and a milestone every 10% of the run."""
    row = trainer.iterate()
    metrics.log(row)
    milestone_every = max(1, trainer.cfg.num_updates // 10)
    run.save_checkpoint(state_fn(), milestone=trainer.update_idx % milestone_every == 0)
    return row


# -- loading what a run holds ----------------------------------------------------------------------
@dataclass
class RunCheckpoint:
    """The checkpoint a later stage uses (best.pt if kept, else latest.pt), with its run's config."""

    config: dict  # the run's config.yaml
    checkpoint: dict
    path: Path  # the checkpoint file

    @property
    def policy_config(self) -> PolicyConfig:
        return PolicyConfig.from_dict(self.checkpoint["policy_config"])

    @cached_property
    def norm(self) -> RunningNorm:
        return RunningNorm.from_state_dict(self.checkpoint["normalizer"])


@dataclass
class LoadedPolicy(RunCheckpoint):
    """A run's checkpoint with its policy built (eval mode)."""

    policy: Any = None

    @property
    def policy_config(self) -> PolicyConfig:
        return self.policy.cfg


def load_run_robot(run_dir: str | Path, config: dict):
    """The robot a run was made on, from the run's own copy (RUN/robot, RunDir.write_robot), so
    that a run evaluates, teaches and is analysed wherever its folder goes (a clone, another
    machine: its config's robot path is absolute) and whatever became of the file it was made
    from. A built robot is rebuilt from its resolved spec.yaml, which gives the run's robot.xml
    exactly; if this morphogen builds it differently now, the run's robot.xml is loaded instead
    (MJCF keeps about 7 digits: sizes and positions within ~1e-6) with a warning. An imported robot is
    its robot.xml and partition.json. A run without a copy: the path its config records."""
    own = Path(run_dir) / "robot"
    if (own / "spec.yaml").is_file():
        robot = load_robot(own / "spec.yaml")
        stored = own / "robot.xml"
        if stored.is_file() and robot.xml != stored.read_text():
            robot = _robot_from_stored_xml(robot, own)
        return robot
    if (own / "robot.xml").is_file() and (own / "partition.json").is_file():
        return load_robot(own)
    return load_robot(config["robot"])


def _robot_from_stored_xml(rebuilt, own: Path):
    import warnings

    import mujoco

    from morphogen.build.assemble import BuiltRobot
    from morphogen.partition import Partition

    warnings.warn(
        f"{own / 'spec.yaml'} builds a robot.xml other than the run's {own / 'robot.xml'} (morphogen "
        "changed since the run); using the run's robot.xml",
        stacklevel=3,
    )
    mjspec = mujoco.MjSpec.from_string((own / "robot.xml").read_text())
    return BuiltRobot(spec=rebuilt.spec, mjspec=mjspec, partition=Partition.load(own / "partition.json"))


CHECKPOINT_CHOICES = ("best_or_latest", "latest")


def load_run_checkpoint(run_dir: str | Path, robot=None, checkpoint: str = "best_or_latest") -> RunCheckpoint:
    """A run's checkpoint, without building its network (which would draw from torch's global
    generator); with `robot`, checked to be that robot's. `checkpoint`: "best_or_latest" (what a
    later stage uses: best.pt when the run kept one, as imitation does) or "latest" (the policy
    the run ended with: latest.pt)."""
    run = RunDir.existing(run_dir)
    if checkpoint not in CHECKPOINT_CHOICES:
        raise RunError(f"checkpoint must be one of {list(CHECKPOINT_CHOICES)}, got {checkpoint!r}")
    path = run.latest if checkpoint == "latest" else run.best_or_latest_path()
    ckpt = read_checkpoint(path)
    if robot is not None:
        check_robot(robot, ckpt["robot"]["partition"], str(path))
    return RunCheckpoint(run.read_config(), ckpt, path)


def load_run_policy(run_dir: str | Path, robot=None, checkpoint: str = "best_or_latest") -> LoadedPolicy:
    """A run's checkpoint (see `load_run_checkpoint`) and its policy, built (this draws from
    torch's global generator, as any network construction does) and loaded, in eval mode."""
    found = load_run_checkpoint(run_dir, robot, checkpoint)
    policy = build_policy(found.policy_config)
    policy.load_state_dict(found.checkpoint["policy"])
    return LoadedPolicy(found.config, found.checkpoint, found.path, policy.eval())
