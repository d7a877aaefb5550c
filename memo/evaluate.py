"""`memo eval`: deterministic returns of a run's policy, optionally a video of one episode."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from memo.envs import make_env
from memo.errors import RunError
from memo.ppo import evaluate
from memo.runs import RunDir, load_run_policy, load_run_robot


def evaluate_run(
    run_dir,
    episodes: int = 10,
    seed: int = 12_345,
    video: str | Path | None = None,
    options: dict | None = None,
    checkpoint: str = "best_or_latest",
    normalized_noise_std: float = 0.0,
    varying_noise_std: float = 0.0,
) -> dict:
    """Deterministic returns of a run's policy over `episodes` episodes of envs seeded `seed`.

    options: env options merged over the run's stored ones (e.g. {"obs_noise_std": 0.05}: the
    same policy evaluated under sensor noise, no further training); checked by EnvOptions, so an
    unknown or invalid one is a RunError naming the valid ones. checkpoint: which policy, as
    memo.runs.load_run_checkpoint: "best_or_latest" (`memo eval`'s: what a later stage would
    use) or "latest" (the policy the run ended with). The result holds the options it ran under.
    normalized_noise_std: Gaussian noise of this std added to the observation after the run's
    normaliser, i.e. of that many of each entry's own std as the run measured it: sensor noise
    in the same proportion on every robot, whatever its units (seeded by `seed`).
    varying_noise_std: raw Gaussian noise of this std (sensor units, before the normaliser, as
    the env option obs_noise_std) on the entries that varied in training only (std >=
    CONSTANT_STD in the run's normaliser): not on structural constants (a module's first body's
    offset from itself reads 0 on every step), which the normaliser's 1 / std would turn into
    hundreds of stds and then its clip (seeded by `seed`).
    """
    cfg = RunDir.existing(run_dir).read_config()
    env_options = merged_env_options(cfg["env_options"], options)
    if video is not None:
        _check_video_path(Path(video))  # before the evaluation: nothing is written for nothing
    robot = load_run_robot(run_dir, cfg)
    loaded = load_run_policy(run_dir, robot, checkpoint)
    env = make_env(robot, cfg["task"], min(episodes, 8), seed, env_options)
    if normalized_noise_std and varying_noise_std:
        raise RunError("give normalized_noise_std or varying_noise_std, not both")
    norm = loaded.norm
    if normalized_noise_std:
        norm = _noisy(norm, normalized_noise_std, seed)
    elif varying_noise_std:
        norm = _noisy_varying(norm, varying_noise_std, seed)
    result = evaluate(env, loaded.policy, norm, episodes, seed=seed)
    result["step"] = int(loaded.checkpoint.get("global_step", 0))
    result["checkpoint"] = loaded.path.name
    if options:
        result["options"] = dict(options)
    if normalized_noise_std:
        result["normalized_noise_std"] = normalized_noise_std
    if varying_noise_std:
        result["varying_noise_std"] = varying_noise_std
        result["noised_entries"] = int(varying_entries(loaded.norm).sum())
    if video is not None:
        record_video(
            make_env(robot, cfg["task"], 1, seed, env_options), loaded.policy, loaded.norm, Path(video)
        )
        result["video"] = str(video)
    return result


def _noisy(norm, std: float, seed: int):
    """`norm` followed by Gaussian noise of `std` (in units of each entry's normalised scale)."""
    if not (std > 0 and np.isfinite(std)):
        raise RunError(f"normalized_noise_std must be a finite number > 0, got {std}")
    gen = torch.Generator().manual_seed(seed)

    def noisy(x: torch.Tensor) -> torch.Tensor:
        y = norm(x) if norm is not None else x
        return y + std * torch.randn(y.shape, generator=gen, dtype=y.dtype)

    return noisy


CONSTANT_STD = 1e-3  # an entry whose std in training stayed below this is a constant, not a sensor


def varying_entries(norm) -> np.ndarray:
    """[obs_dim] bool: the entries whose std in the run's normaliser is at least CONSTANT_STD.
    (On the centipede the structural constants measure ~2e-5, the varying entries 0.01-6.)"""
    return np.sqrt(norm.var) >= CONSTANT_STD


def _noisy_varying(norm, std: float, seed: int):
    """Raw Gaussian noise of `std` on the varying entries (`varying_entries`), then `norm`."""
    if not (std > 0 and np.isfinite(std)):
        raise RunError(f"varying_noise_std must be a finite number > 0, got {std}")
    return raw_noise_then(norm, std, seed, varying_entries(norm))


def raw_noise_then(norm, std: float, seed: int, entries: np.ndarray):
    """`norm` after raw Gaussian noise of `std` on the observation entries where the bool mask
    `entries` [obs_dim] is set (seeded by `seed`; the env option obs_noise_std is all of them)."""
    gen = torch.Generator().manual_seed(seed)
    mask = torch.as_tensor(entries, dtype=torch.float32)

    def noisy(x: torch.Tensor) -> torch.Tensor:
        return norm(x + std * mask * torch.randn(x.shape, generator=gen, dtype=x.dtype))

    return noisy


def merged_env_options(stored: dict, override: dict | None) -> dict:
    """The run's env options with `override` over them, checked by EnvOptions (RunError if an
    option is unknown or out of range)."""
    from morphogen.envs.options import EnvOptions

    merged = {**stored, **(override or {})}
    try:
        EnvOptions.from_kwargs(merged)
    except (TypeError, ValueError) as err:
        raise RunError(f"evaluation env options: {err}") from None
    return merged


def _check_video_path(path: Path) -> None:
    from morphogen.envs.video import VideoError, check_video_path

    try:
        check_video_path(path)
    except VideoError as err:
        raise RunError(str(err)) from None


def record_video(env, policy, norm, path: Path, fps: int = 30, size: tuple[int, int] = (640, 480)) -> None:
    """One deterministic episode of env 0, rendered offscreen (needs MUJOCO_GL=egl or osmesa),
    written to `path`: an .mp4 (needs imageio-ffmpeg) or a .gif, never one for the other."""
    import mujoco

    from morphogen.envs.video import write_video

    _check_video_path(path)
    try:
        renderer = mujoco.Renderer(env.model, height=size[1], width=size[0])
    except (ImportError, RuntimeError, mujoco.FatalError) as err:  # no OpenGL context
        raise RunError(f"cannot render offscreen ({err}); set MUJOCO_GL=egl or osmesa") from None
    data = mujoco.MjData(env.model)
    cam = (
        "track"
        if env.model.ncam and mujoco.mj_name2id(env.model, mujoco.mjtObj.mjOBJ_CAMERA, "track") >= 0
        else -1
    )
    frames = []
    obs = env.reset()
    try:
        with torch.inference_mode():
            for _ in range(int(getattr(env.config, "episode_steps", 128))):
                data.qpos[:], data.qvel[:] = env.sim.qpos[0], env.sim.qvel[0]
                mujoco.mj_forward(env.model, data)
                renderer.update_scene(data, camera=cam)
                frames.append(renderer.render())
                action = policy.action_mean(norm(torch.as_tensor(obs))).clamp(-1, 1).numpy()
                obs, _, term, trunc, _ = env.step(action)
                if np.any(term | trunc):
                    break
    finally:
        renderer.close()
    write_video(path, frames, fps)
