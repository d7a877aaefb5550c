"""Task configurations: pydantic models (extra="forbid"), chosen by name or loaded from YAML.

A task says what the robot must do (reward weights, episode length, frame skip) and what the
scene around it is (terrain, object). Robustness options (noise, broken joints...) are not part
of the task: they are env options, so one task can be evaluated under several of them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError

from morphogen.errors import Problem, SpecError
from morphogen.spec.safe_yaml import read_yaml

# The paper's training terrain is flat and slippery ("frozen"). 0.3 is our pick: low enough that
# feet slip noticeably (robot geoms have friction 1.0; the floor's priority makes its value win),
# high enough that the 6-leg centipede still makes forward progress under random gaits.
FROZEN_FRICTION = 0.3


class _Task(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    name: str
    episode_steps: int = Field(128, gt=0, description="control steps per episode")
    frame_skip: int = Field(4, gt=0, description="physics steps per control step")
    action_weight: float = Field(0.7, ge=0, description="weight of mean(action^2) penalty")
    reset_noise: float = Field(0.1, ge=0, description="joint angles ~ U(-r, r) rad at reset")


class LocomotionTask(_Task):
    """Walk forward (+x): forward velocity + orientation terms - action penalty."""

    kind: Literal["locomotion"] = "locomotion"
    terrain: Literal["flat", "frozen", "ridged", "gap", "stepped"] = "frozen"
    friction: float = Field(FROZEN_FRICTION, gt=0, description="floor / terrain sliding friction")
    terrain_seed: int = 0
    forward_weight: float = 1.0
    orientation_weight: float = 0.1
    flip_threshold: float = Field(0.0, description="terminate when root up-axis z drops below")


# The MeMo reference code's grasping action: each joint's position target moves by at most this
# much per control step (rad for hinges; the claw's lift slide reads it in m, see GraspTask).
RELATIVE_SCALE = 0.12


class GraspTask(_Task):
    """Close the fingers on the object and lift it `target_lift` m above its resting height.

    Actions (`action_mode`):
    - "relative" (default; the MeMo reference code's): a in [-1, 1] moves each joint's position
      target from its current value, ctrl = clip(q + relative_scale * ctrl_limit * a, joint
      range) (ctrl_limit: the env option, 1 by default), so every actuated joint needs a
      position servo (`actuator: position` in the robot YAML, as the shipped claws have). The scale is in rad for hinges and m for slides. On the claw's lift
      (range 0.35 m) 0.12 m is a third of the range, but the servo chases the target rather
      than reaching it in a step: at a = 1 the lift moves ~0.018 m per control step (0.9 m/s),
      crossing its range in ~20 of the episode's 100 steps (a finger's base: 0.046 rad, ~34
      steps), its push bounded by kp * 0.12 (kp: morphogen/spec/modules.py). So the slide keeps
      the reference's 0.12; `relative_scale` is one number for every joint.
    - "absolute": a maps linearly onto each actuator's ctrlrange (the torque claw's mapping).
    """

    kind: Literal["grasp"] = "grasp"
    episode_steps: int = Field(100, gt=0)
    action_weight: float = Field(0.01, ge=0)
    object: Literal["cube", "sphere"] = "cube"
    object_size: float = Field(0.03, gt=0)
    target_lift: float = Field(0.1, gt=0, description="m above the object's rest height = success")
    reach_weight: float = 1.0
    lift_weight: float = 2.0
    lift_gate: float = Field(
        0.0,
        ge=0,
        description="m; > 0: the lift term is paid only while every fingertip is within this "
        "distance of the object's centre (the reference's in-contact gate); 0: always",
    )
    lift_clip: bool = Field(
        True, description="clip the lift term at target_lift; False: linear in the height"
    )
    action_mode: Literal["relative", "absolute"] = Field(
        "relative",
        description="relative: position target = q + relative_scale * a; absolute: a -> ctrlrange",
    )
    relative_scale: float = Field(
        RELATIVE_SCALE, gt=0, description="relative mode: largest target step per control step (rad or m)"
    )


TaskConfig = Annotated[Union[LocomotionTask, GraspTask], Field(discriminator="kind")]
_ADAPTER: TypeAdapter = TypeAdapter(TaskConfig)


def _gated_grasp(obj: Literal["cube", "sphere"], gate: float) -> GraspTask:
    """The reference's grasp reward shape on `obj` (see TASKS), the lift gated at `gate` m."""
    return GraspTask(
        name=f"grasp-{obj}-gated", object=obj, reach_weight=10.0, lift_weight=100.0, lift_gate=gate,
        lift_clip=False, action_weight=0.0, reset_noise=0.0, episode_steps=62,
    )  # fmt: skip


TASKS: dict[str, LocomotionTask | GraspTask] = {
    "locomotion-frozen": LocomotionTask(name="locomotion-frozen", terrain="frozen"),
    "locomotion-flat": LocomotionTask(name="locomotion-flat", terrain="flat", friction=1.0),
    "locomotion-ridged": LocomotionTask(name="locomotion-ridged", terrain="ridged", friction=1.0),
    "locomotion-gap": LocomotionTask(name="locomotion-gap", terrain="gap", friction=1.0),
    "locomotion-stepped": LocomotionTask(name="locomotion-stepped", terrain="stepped", friction=1.0),
    "grasp-cube": GraspTask(name="grasp-cube", object="cube"),
    "grasp-sphere": GraspTask(name="grasp-sphere", object="sphere"),
    # The reference's reward shape (rl_DiffHand/environments/grasping.py, AllRelClawGraspCube /
    # AllRelClawGraspSphere; its lengths in cm, here in m): reach -0.1 per cm of mean fingertip
    # distance, lift 10 per cm of height, unclipped, paid only while every fingertip is within
    # 2.07 cube half-sizes (1.5 sphere radii) of the centre; no action penalty, no reset noise,
    # episodes of its 1.25 s (62 steps of 20 ms). What stays ours: the global observation, the
    # physics, the claw (docs/MEMO.md, "The grasp task").
    "grasp-cube-gated": _gated_grasp("cube", 0.062),
    "grasp-sphere-gated": _gated_grasp("sphere", 0.045),
}


def load_task(path: str | Path) -> LocomotionTask | GraspTask:
    """A task from YAML; `extends: <task name>` starts from a named task. Raises SpecError.

    Read within morphogen.spec.safe_yaml's limits; `extends` names a built-in task, never a file.
    """
    path = Path(path)
    data = read_yaml(path, "task file") or {}
    if not isinstance(data, dict):
        raise SpecError.single(str(path), "", "a task file must be a YAML mapping (key: value lines)")
    base = data.pop("extends", None)
    if base is not None:
        if not isinstance(base, str) or base not in TASKS:
            raise SpecError.single(
                str(path), "extends", f"must name a built-in task, one of: {', '.join(TASKS)} (got {base!r})"
            )
        data = {**TASKS[base].model_dump(), **data}
    data.setdefault("name", path.stem)
    try:
        return _ADAPTER.validate_python(data)
    except ValidationError as err:
        problems = [_problem(path, e) for e in err.errors()]
        raise SpecError(problems) from None


def _problem(path: Path, error) -> Problem:
    loc = [str(part) for part in error["loc"]]
    if loc and loc[0] in ("locomotion", "grasp"):
        loc = loc[1:]  # pydantic prefixes the discriminator tag; the user never wrote it
    return Problem(str(path), ".".join(loc) or "kind", error["msg"].removeprefix("Value error, "))


def get_task(task: str | Path | LocomotionTask | GraspTask) -> LocomotionTask | GraspTask:
    """A task by name, by YAML path, or passed through. Unknown names list the valid ones."""
    if isinstance(task, (LocomotionTask, GraspTask)):
        return task
    task = str(task)
    if task in TASKS:
        return TASKS[task]
    if task.endswith((".yaml", ".yml")) and Path(task).exists():
        return load_task(task)
    raise ValueError(f"unknown task {task!r}; valid tasks: {sorted(TASKS)} (or a task YAML path)")
