"""Control steps/s of the batched env vs the raw physics ceiling and the Gymnasium single env.

    .venv/bin/python benchmarks/env_speed.py [--seconds 0.6] [--repeats 3] [--envs 8 16 32]

For each robot and N, all measured in this run on the same scene model and frame skip:
  ceiling  bare `mj_step(model, data, frame_skip)` loops over N MjData on 2 Python threads
           (mj_step releases the GIL), random controls, no observations; each MjData goes back
           to the home keyframe every episode_steps control steps, as the env's episodes do, so
           both simulate the same states (a robot lying on the floor after hundreds of steps of
           random control has other contacts, and another cost, than one standing);
  batched  `make_env(..., num_envs=N).step(random actions)`: physics + obs + reward + resets;
  gym      `gymnasium.make("morphogen/...-v0")` single env, with Gymnasium's default wrappers.
Rates are env control steps per second (one control step = frame_skip physics steps), medians;
batch/ceil is the median of per-pair ratios. The cores are shared: read ratios, not rates.
"""

from __future__ import annotations

import argparse
import statistics
import threading
import time
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np

import morphogen
from morphogen.envs import make_env

ROOT = Path(__file__).resolve().parents[1]
CASES = (
    ("centipede-6", "locomotion-frozen", "morphogen/Locomotion-v0"),
    ("centipede-12", "locomotion-frozen", "morphogen/Locomotion-v0"),
    ("claw-4", "grasp-cube", "morphogen/Grasp-v0"),
)


def _timed(run_steps, n_per_call: int, seconds: float) -> float:
    """Steps/s of `run_steps(k)` (which does k calls of n_per_call env steps), about `seconds` long."""
    run_steps(2)  # warm up
    k, elapsed = 4, 0.0
    while elapsed < seconds / 4:  # grow the call count until a run is long enough to time
        k *= 2
        t = time.perf_counter()
        run_steps(k)
        elapsed = time.perf_counter() - t
    k = max(1, int(k * seconds / elapsed))
    t = time.perf_counter()
    run_steps(k)
    return k * n_per_call / (time.perf_counter() - t)


def ceiling(
    model: mujoco.MjModel, n: int, frame_skip: int, episode_steps: int, seconds: float, nthread: int = 2
) -> float:
    """Env steps/s of bare mj_step loops over n MjData split across nthread Python threads."""
    datas = [mujoco.MjData(model) for _ in range(n)]
    for d in datas:
        mujoco.mj_resetDataKeyframe(model, d, model.key("home").id)
    ctrl = np.random.default_rng(0).uniform(-1, 1, (64, model.nu))
    shares = [datas[i::nthread] for i in range(nthread)]

    home = model.key("home").id
    clock = [0]  # control steps since the last reset, shared by the threads' loops

    def loop(share, k):
        for step in range(k):
            reset = (clock[0] + step) % episode_steps == 0
            for d in share:
                if reset:
                    mujoco.mj_resetDataKeyframe(model, d, home)
                d.ctrl[:] = ctrl[step % 64]
                mujoco.mj_step(model, d, frame_skip)

    def run(k):
        threads = [threading.Thread(target=loop, args=(s, k)) for s in shares]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        clock[0] += k

    return _timed(run, n, seconds)


def batched(robot, task: str, n: int, seconds: float) -> tuple[float, mujoco.MjModel, int, int]:
    env = make_env(robot, task, num_envs=n, seed=0)
    env.reset()
    actions = np.random.default_rng(0).uniform(-1, 1, (64, n, env.act_dim))

    def run(k):
        for step in range(k):
            env.step(actions[step % 64])

    return _timed(run, n, seconds), env.model, env.config.frame_skip, env.config.episode_steps


def gym_single(path: Path, task: str, env_id: str, seconds: float) -> float:
    env = gym.make(env_id, robot=str(path), task=task)
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-1, 1, (64, *env.action_space.shape)).astype(np.float32)

    def run(k):
        for step in range(k):
            _, _, terminated, truncated, _ = env.step(actions[step % 64])
            if terminated or truncated:
                env.reset()

    return _timed(run, 1, seconds)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=0.6, help="length of each timed run")
    parser.add_argument("--repeats", type=int, default=3, help="median over this many runs")
    parser.add_argument("--envs", type=int, nargs="+", default=[8, 16, 32])
    args = parser.parse_args()
    med = lambda f: statistics.median(f() for _ in range(args.repeats))  # noqa: E731
    print(
        f"{'robot':<13} {'N':>3} {'ceiling/s':>10} {'batched/s':>10} {'batch/ceil':>10} "
        f"{'gym/s':>8} {'batch/gym':>9} {'gym/ceil':>8}"
    )
    for name, task, env_id in CASES:
        path = ROOT / "robots" / f"{name}.yaml"
        robot = morphogen.build_file(path)
        gym_rate = med(lambda: gym_single(path, task, env_id, args.seconds))  # noqa: B023
        for n in args.envs:
            # Ceiling and batched alternate, and the ratio is taken per pair, so load from other
            # processes on the shared cores drifts out of the ratio rather than into it.
            pairs = []
            for _ in range(args.repeats):
                rate, model, fs, episode = batched(robot, task, n, args.seconds)
                pairs.append((ceiling(model, n, fs, episode, args.seconds), rate))
            c = statistics.median(p[0] for p in pairs)
            b = statistics.median(p[1] for p in pairs)
            ratio = statistics.median(p[1] / p[0] for p in pairs)
            print(
                f"{name:<13} {n:>3} {c:>10.0f} {b:>10.0f} {ratio:>10.2f} {gym_rate:>8.0f} "
                f"{b / gym_rate:>9.1f} {gym_rate / c:>8.2f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
