"""Offscreen video of one episode (set MUJOCO_GL=egl on a headless machine)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import imageio.v2 as imageio
import numpy as np

from morphogen.envs.gym_env import GraspEnv, LocomotionEnv
from morphogen.tasks import get_task


def _has_ffmpeg() -> bool:
    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        return False
    return True


def record(
    robot,
    task="locomotion-frozen",
    path: str | Path = "episode.mp4",
    policy: Callable[[np.ndarray], np.ndarray] | None = None,
    seed: int = 0,
    width: int = 480,
    height: int = 360,
    **options,
) -> Path:
    """Roll out one episode with `policy(obs [obs_dim]) -> action [act_dim]` (default: random,
    seeded) and write it to `path`. Writes mp4 when imageio-ffmpeg is installed, else a gif
    next to `path`. Returns the written path."""
    cls = GraspEnv if get_task(task).kind == "grasp" else LocomotionEnv
    env = cls(robot, task, render_mode="rgb_array", width=width, height=height, **options)
    rng = np.random.default_rng(seed)
    policy = policy or (lambda obs: rng.uniform(-1, 1, env.action_space.shape))
    obs, _ = env.reset(seed=seed)
    frames, done = [env.render()], False
    while not done:
        obs, _, terminated, truncated, _ = env.step(policy(obs))
        frames.append(env.render())
        done = terminated or truncated
    env.close()
    path = Path(path)
    if path.suffix == ".mp4" and not _has_ffmpeg():
        path = path.with_suffix(".gif")
    path.parent.mkdir(parents=True, exist_ok=True)
    fps = env.metadata["render_fps"]
    if path.suffix == ".gif":
        imageio.mimsave(path, frames, duration=1000 / fps)
    else:
        imageio.mimsave(path, frames, fps=fps, macro_block_size=8)
    return path
