"""The per-step observation statistics (the reference's VecNormalize, PPOConfig.obs_norm_update
"step") in a real rollout: what they add to PPO's collection, and their update alone against the
numpy merge it replaced.

    .venv/bin/python benchmarks/obs_norm_speed.py [--robots claw-5 centipede-12] [--rounds 6]

  collect   PPO.collect() of an MLP policy (the robot's cpu-scale rollout), per step ("step")
            and per rollout ("rollout"): CPU time per env step, median over rounds that
            alternate the two; the ratio is what per-step statistics cost in collection
  update    RunningNorm.update on one step's observations [num_envs, obs_dim] and the
            normaliser the next step needs: the compiled merge (in place, the normaliser made
            once) against the numpy merge it replaced plus a new normaliser per step (the
            statistics are the same to the bit: tests/memo/test_ppo.py)
CPU time (time.process_time), one torch thread.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch

ROOT = Path(__file__).resolve().parents[1]
ROLLOUTS = {"claw-5": ("grasp-cube", 16, 100), "centipede-12": ("locomotion-frozen", 8, 256)}


def numpy_update(norm, x: np.ndarray) -> None:
    """RunningNorm.update before its merge was compiled."""
    from memo.normalize import _column_moments

    n = x.shape[0]
    b_mean, b_var = _column_moments(x)
    delta, tot = b_mean - norm.mean, norm.count + n
    new_mean = norm.mean + delta * n / tot
    m2 = norm.var * norm.count + b_var * n + delta**2 * norm.count * n / tot
    m = norm.update_mask
    norm.mean[m], norm.var[m], norm.count[m] = new_mean[m], (m2 / tot)[m], tot[m]
    norm._cache = None


def time_collect(robot: str, mode: str, rounds: int) -> list[float]:
    from memo.envs import load_robot, make_env
    from memo.networks import NetConfig, build_policy, policy_config
    from memo.ppo import PPO, PPOConfig

    task, envs, steps = ROLLOUTS[robot]
    env = make_env(load_robot(ROOT / "robots" / f"{robot}.yaml"), task, envs, 0)
    torch.manual_seed(0)
    policy = build_policy(policy_config("mlp", env, NetConfig()))
    cfg = PPOConfig(total_steps=envs * steps * 100, num_envs=envs, num_steps=steps, obs_norm_update=mode)
    ppo = PPO(env, policy, cfg, seed=0)
    ppo._reset()
    ppo.collect()  # warm-up (compiles)
    out = []
    for _ in range(rounds):
        t = time.process_time()
        ppo.collect()
        out.append((time.process_time() - t) / (envs * steps))
    return out


def time_update(dim: int, rows: int, repeats: int = 2000) -> tuple[float, float]:
    from memo.normalize import RunningNorm

    x = np.random.default_rng(0).normal(size=(rows, dim)).astype(np.float32)
    fast, slow = RunningNorm(dim), RunningNorm(dim)
    fast.update(x), numpy_update(slow, x), slow.rollout_normalizer()  # warm-up
    t = time.process_time()
    for _ in range(repeats):
        fast.update(x)
    compiled = (time.process_time() - t) / repeats
    t = time.process_time()
    for _ in range(repeats):
        numpy_update(slow, x)
        slow.rollout_normalizer()
    return compiled, (time.process_time() - t) / repeats


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robots", nargs="+", default=list(ROLLOUTS))
    ap.add_argument("--rounds", type=int, default=6)
    args = ap.parse_args()
    torch.set_num_threads(1)
    for robot in args.robots:
        times = {"step": [], "rollout": []}
        for r in range(args.rounds):  # alternate, so a slow spell hits both modes
            for mode in ("step", "rollout") if r % 2 == 0 else ("rollout", "step"):
                times[mode] += time_collect(robot, mode, 1)
        step, rollout = (float(np.median(times[m])) for m in ("step", "rollout"))
        ratio = float(np.median(np.array(times["step"]) / np.array(times["rollout"])))
        print(f"{robot}: collect per env step {step * 1e6:.0f} us per step, {rollout * 1e6:.0f} us per rollout "
              f"(step / rollout {ratio:.3f})")  # fmt: skip
        from memo.envs import load_robot, make_env

        task, envs, _ = ROLLOUTS[robot]
        dim = make_env(load_robot(ROOT / "robots" / f"{robot}.yaml"), task, 1, 0).obs_dim
        compiled, numpy = time_update(dim, envs)
        print(f"  update of {envs} x {dim}: compiled {compiled * 1e6:.1f} us, numpy merge + new normaliser "
              f"{numpy * 1e6:.1f} us ({numpy / compiled:.1f}x)")  # fmt: skip


if __name__ == "__main__":
    main()
