"""The one place `memo` builds robots and envs, turning morphogen's errors into RunErrors."""

from __future__ import annotations

import os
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


def physics_threads() -> int:
    """Physics threads per env: $MEMO_THREADS (default 2, both cores of the target machine).

    The experiment runner sets MEMO_THREADS=1 so that N jobs on N cores don't oversubscribe."""
    value = os.environ.get("MEMO_THREADS", "2")
    if not value.isdigit() or int(value) < 1:
        raise RunError(f"MEMO_THREADS must be a positive integer, got {value!r}")
    return int(value)


def make_env(robot, task: str, num_envs: int, seed: int, options: dict | None = None):
    """BatchedEnv of `robot` (BuiltRobot) on `task`; RunError if the task is unknown or unfit."""
    from morphogen.envs import make_env as _make

    check_task(task)
    try:
        return _make(
            robot, task=task, num_envs=num_envs, seed=seed, nthread=physics_threads(), **(options or {})
        )
    except (ValueError, TypeError) as err:
        raise RunError(f"cannot make env {task!r} for {robot.name}: {err}") from None
