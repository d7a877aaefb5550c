"""PPO env steps/s end to end on one robot, against the env's raw rate and stable-baselines3.

    .venv/bin/python benchmarks/train_speed.py [--robot robots/centipede-12.yaml] [--updates 6]

All three measured in this run with the same rollout (num_envs x num_steps) and minibatch size:
  ceiling  BatchedEnv stepping random actions, no policy (the 2-thread physics ceiling)
  memo     memo.ppo.PPO, MLP policy and modular policy (collection + update wall clock)
  sb3      stable-baselines3 PPO (MlpPolicy, same sizes) on a vector env of the Gymnasium env
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch


def ceiling(robot, task, num_envs, steps) -> float:
    from morphogen.envs import make_env

    env = make_env(robot, task=task, num_envs=num_envs, seed=0)
    env.reset()
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1, 1, (steps, num_envs, env.act_dim))
    t = time.perf_counter()
    for a in acts:
        env.step(a)
    return steps * num_envs / (time.perf_counter() - t)


def memo_rate(robot, task, kind, num_envs, num_steps, minibatches, updates, update_threads=0) -> float:
    import morphogen
    from memo.networks import build_policy
    from memo.ppo import PPO, PPOConfig
    from memo.train import NetConfig, policy_config
    from morphogen.envs import make_env

    built = morphogen.build_file(robot)
    env = make_env(built, task=task, num_envs=num_envs, seed=0)
    cfg = PPOConfig(
        total_steps=num_envs * num_steps * (updates + 1),
        num_envs=num_envs,
        num_steps=num_steps,
        minibatches=minibatches,
        **({"update_threads": update_threads} if update_threads else {}),
    )
    torch.manual_seed(0)
    trainer = PPO(env, build_policy(policy_config(kind, env, NetConfig())), cfg)
    trainer.iterate()  # warm-up: allocations, first normaliser update
    t = time.perf_counter()
    for _ in range(updates):
        trainer.iterate()
    return updates * cfg.batch_size / (time.perf_counter() - t)


def sb3_rate(robot, task, num_envs, num_steps, minibatch, updates) -> float:
    from stable_baselines3 import PPO as SB3PPO
    from stable_baselines3.common.env_util import make_vec_env

    import morphogen  # noqa: F401  (registers morphogen/Locomotion-v0)

    gym_id = "morphogen/Grasp-v0" if task.startswith("grasp") else "morphogen/Locomotion-v0"
    venv = make_vec_env(gym_id, n_envs=num_envs, seed=0, env_kwargs={"robot": robot, "task": task})
    model = SB3PPO(
        "MlpPolicy",
        venv,
        n_steps=num_steps,
        batch_size=minibatch,
        n_epochs=10,
        gamma=0.995,
        gae_lambda=0.95,
        learning_rate=3e-4,
        max_grad_norm=0.5,
        seed=0,
        verbose=0,
        device="cpu",
    )
    model.learn(num_envs * num_steps)  # warm-up
    t = time.perf_counter()
    model.learn(num_envs * num_steps * updates, reset_num_timesteps=False)
    return num_envs * num_steps * updates / (time.perf_counter() - t)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", default="robots/centipede-12.yaml")
    ap.add_argument("--task", default="locomotion-frozen")
    ap.add_argument("--num-envs", type=int, default=8)
    ap.add_argument("--num-steps", type=int, default=256)
    ap.add_argument("--minibatches", type=int, default=4, help="8 x 256 / 4 = minibatch 512")
    ap.add_argument("--updates", type=int, default=6)
    ap.add_argument("--skip-sb3", action="store_true")
    ap.add_argument(
        "--update-threads",
        type=int,
        default=0,
        help="memo's torch threads in the update (0: PPOConfig default)",
    )
    a = ap.parse_args()
    mb = a.num_envs * a.num_steps // a.minibatches
    print(
        f"{a.robot} {a.task}: {a.num_envs} envs x {a.num_steps} steps, minibatch {mb}, 10 epochs, "
        f"{a.updates} updates, memo update threads {a.update_threads or 'default'}"
    )
    ceil = ceiling(a.robot, a.task, a.num_envs, a.num_steps * a.updates)
    rows = {"ceiling (no policy)": ceil}
    for kind in ("mlp", "modular"):
        rows[f"memo PPO {kind}"] = memo_rate(
            a.robot, a.task, kind, a.num_envs, a.num_steps, a.minibatches, a.updates, a.update_threads
        )
    if not a.skip_sb3:
        rows["sb3 PPO mlp"] = sb3_rate(a.robot, a.task, a.num_envs, a.num_steps, mb, a.updates)
    sb3 = rows.get("sb3 PPO mlp")
    print(f"{'':24s} {'steps/s':>9s} {'/ceiling':>9s} {'/sb3':>7s}")
    for name, r in rows.items():
        print(f"{name:24s} {r:9.0f} {r / ceil:9.2f} {r / sb3 if sb3 else float('nan'):7.2f}")


if __name__ == "__main__":
    main()
