"""Control steps/s of the batched env vs the raw physics ceiling and the Gymnasium single env.

    .venv/bin/python benchmarks/env_speed.py [--seconds 0.6] [--repeats 3] [--envs 8 16 32]

For each robot and N, all measured in this run on the same scene model and frame skip:
  ceiling  bare `mj_step(model, data, frame_skip)` loops over N MjData on 2 Python threads
           (mj_step releases the GIL), no observations, no rewards, replaying the env's own
           physics exactly: MjData i gets env i's actions (same table, mapped onto the
           ctrlrange as the env maps them; for the grasp task's relative actions, targets
           clip(q + 0.12 * a) from each MjData's own joint positions) and is reset, with the env's seeded reset noise,
           at the steps where env i's episodes ended in a recording run of the env. So both
           simulate the same states, bit for bit (checked before timing): the ratio is the
           env's overhead and nothing else. (States matter: a robot lying on its back has other
           contacts, and another cost, than one standing; N copies driven by one control row
           are N identical, cheaper sims, which this benchmark's first version timed.);
  batched  `make_env(..., num_envs=N).step(random actions)`: physics + obs + reward + resets;
  gym      `gymnasium.make("morphogen/...-v0")` single env, with Gymnasium's default wrappers, on
           its own physics threads (the count is read from the env and printed: 1, as the
           Gymnasium env makes its 1-env BatchedEnv with nthread=1).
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


class Ceiling:
    """Bare mj_step loops replaying `env`'s physics for `actions` (see the module docstring)."""

    def __init__(self, env, actions: np.ndarray, record_steps: int, nthread: int = 2):
        self.model, self.n, self.nthread = env.model, env.num_envs, nthread
        self.frame_skip, self.home = env.config.frame_skip, env.model.key("home").id
        self.joint_qpos, self.noise_scale = env.idx.joint_qpos, env.reset_noise_scale
        lo, hi = self.model.actuator_ctrlrange[env.idx.actuator].T
        self.ctrl = np.zeros((len(actions), self.n, self.model.nu))  # [table step, env, actuator]
        self.ctrl[:, :, env.idx.actuator] = (lo + hi) / 2 + (hi - lo) / 2 * actions
        # Relative (grasp) actions: ctrl = clip(q + step, range), step = scale * a, q read per step.
        self.relative = getattr(env.config, "action_mode", "absolute") == "relative"
        if self.relative:
            self.steps = env.config.relative_scale * env.options.ctrl_limit * np.clip(actions, -1, 1)
            self.actuator, self.lo, self.hi = env.idx.actuator, lo, hi
        # reset_at[t, i]: env i starts an episode at step t (every env does at t = 0)
        env.reset(seed=0)
        self.reset_at = np.ones((record_steps, self.n), dtype=bool)
        for t in range(1, record_steps):
            _, _, terminated, truncated, _ = env.step(actions[(t - 1) % len(actions)])
            self.reset_at[t] = terminated | truncated
        self.final_qpos = env.sim.qpos.copy()  # after record_steps - 1 steps, for check()
        # Allocated once, outside the timing: every run starts by resetting each one (t = 0).
        self.datas = [mujoco.MjData(self.model) for _ in range(self.n)]

    def run(self, steps: int) -> list[mujoco.MjData]:
        """Step the MjData copies `steps` control steps from the start, on nthread threads."""
        if steps > len(self.reset_at):
            raise RuntimeError(f"ceiling needs {steps} recorded steps, has {len(self.reset_at)}: record more")
        datas = self.datas
        rngs = [np.random.default_rng(i) for i in range(self.n)]  # the env's, seeded 0 + i

        def loop(ids):
            for t in range(steps):
                for i in ids:
                    d = datas[i]
                    if self.reset_at[t, i]:
                        mujoco.mj_resetDataKeyframe(self.model, d, self.home)
                        d.qpos[self.joint_qpos] += (
                            rngs[i].uniform(-1, 1, len(self.noise_scale)) * self.noise_scale
                        )
                    if self.relative:
                        target = d.qpos[self.joint_qpos] + self.steps[t % len(self.steps), i]
                        d.ctrl[self.actuator] = np.clip(target, self.lo, self.hi)
                    else:
                        d.ctrl[:] = self.ctrl[t % len(self.ctrl), i]
                    mujoco.mj_step(self.model, d, self.frame_skip)

        threads = [
            threading.Thread(target=loop, args=(range(k, self.n, self.nthread),)) for k in range(self.nthread)
        ]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        return datas

    def check(self) -> None:
        """The replay ends in the env's final state, bit for bit, or the ratio means nothing.

        Envs whose episode ended on the last recorded step are left out: the env has already
        reset them (autoreset); the replay would only at its next step."""
        datas = self.run(len(self.reset_at) - 1)
        same = ~self.reset_at[-1]
        qpos = np.stack([d.qpos for d in datas])[same]
        if not np.array_equal(qpos, self.final_qpos[same]):
            gap = np.abs(qpos - self.final_qpos[same]).max()
            raise AssertionError(f"ceiling replay left the env's trajectory (max |dq| {gap:.3g})")

    def rate(self, seconds: float) -> float:
        return _timed(lambda k: self.run(k), self.n, seconds)


def batched(env, actions: np.ndarray, seconds: float) -> float:
    env.reset(seed=0)
    steps = [0]

    def run(k):
        for _ in range(k):
            env.step(actions[steps[0] % len(actions)])
            steps[0] += 1

    return _timed(run, env.num_envs, seconds)


def gym_threads(path: Path, task: str, env_id: str) -> int:
    """Physics threads of the Gymnasium single env (those of the BatchedEnv it wraps)."""
    env = gym.make(env_id, robot=str(path), task=task)
    try:
        return env.unwrapped.env.nthread
    finally:
        env.close()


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
    threads = {
        name: gym_threads(ROOT / "robots" / f"{name}.yaml", task, env_id) for name, task, env_id in CASES
    }
    gym_col = "/".join(map(str, sorted(set(threads.values()))))
    print(
        f"ceiling: bare mj_step on 2 Python threads; batched: make_env's default physics threads "
        f"(min(2, N)); gym = Gymnasium single env ({gym_col} physics thread"
        f"{'' if gym_col == '1' else 's'}, read from the env)"
    )
    print(
        f"{'robot':<13} {'N':>3} {'ceiling/s':>10} {'batched/s':>10} {'batch/ceil':>10} "
        f"{f'gym({gym_col}thr)/s':>13} {'batch/gym':>9} {'gym/ceil':>8}"
    )
    for name, task, env_id in CASES:
        path = ROOT / "robots" / f"{name}.yaml"
        robot = morphogen.build_file(path)
        gym_rate = med(lambda: gym_single(path, task, env_id, args.seconds))  # noqa: B023
        for n in args.envs:
            # Ceiling and batched alternate, and the ratio is taken per pair, so load from other
            # processes on the shared cores drifts out of the ratio rather than into it.
            env = make_env(robot, task, num_envs=n, seed=0)
            actions = np.random.default_rng(0).uniform(-1, 1, (64, n, env.act_dim))
            first = batched(env, actions, args.seconds)
            # The ceiling's timed runs are a few times seconds * rate long, so record beyond that.
            ceil = Ceiling(
                make_env(robot, task, num_envs=n, seed=0), actions, int(8 * args.seconds * first / n) + 64
            )
            ceil.check()
            pairs = []
            for _ in range(args.repeats):
                rate = batched(env, actions, args.seconds)
                pairs.append((ceil.rate(args.seconds), rate))
            c = statistics.median(p[0] for p in pairs)
            b = statistics.median(p[1] for p in pairs)
            ratio = statistics.median(p[1] / p[0] for p in pairs)
            print(
                f"{name:<13} {n:>3} {c:>10.0f} {b:>10.0f} {ratio:>10.2f} {gym_rate:>13.0f} "
                f"{b / gym_rate:>9.1f} {gym_rate / c:>8.2f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
