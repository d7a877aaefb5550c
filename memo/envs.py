"""The one place `memo` builds robots and envs, turning morphogen's errors into RunErrors."""

from __future__ import annotations

from pathlib import Path

from memo.errors import RunError


def load_robot(path: str | Path):
    """YAML -> BuiltRobot, with morphogen's spec/build errors as RunError."""
    import morphogen

    path = Path(path)
    if not path.is_file():
        raise RunError(f"no robot file at {path}")
    try:
        return morphogen.build_file(path)
    except (morphogen.SpecError, morphogen.BuildError, ValueError) as err:
        raise RunError(str(err)) from None


def check_task(task: str) -> None:
    from morphogen.tasks import TASKS

    if task not in TASKS and not Path(task).is_file():
        raise RunError(f"unknown task {task!r}; known tasks: {', '.join(TASKS)} (or a task YAML path)")


def make_env(robot, task: str, num_envs: int, seed: int, options: dict | None = None):
    """BatchedEnv of `robot` (BuiltRobot) on `task`; RunError if the task is unknown or unfit."""
    from morphogen.envs import make_env as _make

    check_task(task)
    try:
        return _make(robot, task=task, num_envs=num_envs, seed=seed, **(options or {}))
    except (ValueError, TypeError) as err:
        raise RunError(f"cannot make env {task!r} for {robot.name}: {err}") from None
