"""DAgger (`memo imitate`) speed per iteration: collection against the env's ceiling, the
supervised epoch against PPO's update on as many samples.

    .venv/bin/python benchmarks/imitation_speed.py [--robot robots/centipede-12.yaml] [--rounds 8]

An expert (an MLP policy, freshly initialised: timing needs no trained one) and a modular
student (NetConfig() defaults: the master reads the whole observation), with the settings
`memo imitate` uses for the task (memo.cli._imitation_cfg: lr and batch size from
memo.envs.TASK_DEFAULTS, 8 envs x 256 steps per iteration, noise std 1 on the master output).
Contestants, each timed once per round:

  ceiling     the batched env stepping random actions, no policy, num_envs x steps_per_iter
              steps (the physics + env cost alone of one collection)
  replay      the same, stepping the actions the last collection took from its start state:
              the physics of the collection itself (a student that barely moves keeps the
              robot standing on its legs, a different contact load from random actions)
  collect     memo.imitation.Dagger.collect: the student acting (deterministic, as imitate's
              default), the expert relabelling every visited state, the chunk saved to disk
              and aggregated: the first half of Dagger.iterate
  epoch       memo.imitation.Dagger.train: the one epoch of Adam per iteration that imitate
              runs, over the dataset aggregated after --dataset-iters iterations (collected
              by the real code before the rounds; the dataset stays that size), its
              minibatches prepared on a second thread as in a run whose physics has 2 threads
  validate    memo.imitation.nll over a held-out expert dataset of --val-episodes episodes
              (memo.imitation.expert_dataset), the rest of Dagger.iterate
  PPO update  memo.ppo.PPO.update of the same modular policy on one collected rollout of
              num_envs x steps_per_iter, with epochs = --dataset-iters and minibatches of the
              imitation batch size: the same number of samples in minibatches of the same size
              as the epoch (PPO also trains its critic, on a second thread: PPO's own path)

Everything is built and warmed up first, then timed in rounds, in an order that rotates, so a
slow spell of this shared machine hits them alike. Reported: medians over rounds, and the
medians of each round's ratios.
"""

from __future__ import annotations

import argparse
import tempfile
import time
import types
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch


def timed(fn: Callable[[], object]) -> Callable[[], tuple[float, float]]:
    """fn -> a call returning (wall seconds, CPU seconds of this process, all its threads)."""

    def run() -> tuple[float, float]:
        t, c = time.perf_counter(), time.process_time()
        fn()
        return time.perf_counter() - t, time.process_time() - c

    return run


def main() -> None:
    from memo.cli import _imitation_cfg
    from memo.envs import load_robot, make_env
    from memo.imitation import Dagger, expert_dataset, nll
    from memo.networks import NetConfig, build_policy, policy_config
    from memo.normalize import RunningNorm
    from memo.ppo import PPO, PPOConfig

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", default="robots/centipede-12.yaml")
    ap.add_argument("--task", default="locomotion-frozen")
    ap.add_argument("--num-envs", type=int, default=8)
    ap.add_argument("--steps-per-iter", type=int, default=256)
    ap.add_argument(
        "--dataset-iters",
        type=int,
        default=10,
        help="the epoch's dataset: what this many iterations aggregate (PPO: as many epochs)",
    )
    ap.add_argument("--val-episodes", type=int, default=50)
    ap.add_argument("--rounds", type=int, default=8)
    a = ap.parse_args()

    torch.manual_seed(0)
    robot = load_robot(a.robot)
    cfg = _imitation_cfg(a.task, 175, a.steps_per_iter, a.num_envs, 1.0, "none", a.val_episodes)
    n = cfg.num_envs * cfg.steps_per_iter
    if n % cfg.batch_size:
        raise SystemExit(
            f"the batch size {cfg.batch_size} must divide a rollout of {n} for PPO's minibatches"
        )
    envs = [make_env(robot, a.task, cfg.num_envs, seed) for seed in range(6)]
    expert = build_policy(policy_config("mlp", envs[0], NetConfig())).eval()
    # The normaliser of states random actions visit (an expert's would hold its own run's).
    acts = np.random.default_rng(0).uniform(-1, 1, (cfg.steps_per_iter, cfg.num_envs, envs[0].act_dim))
    norm = RunningNorm(envs[0].obs_dim)
    envs[0].reset(seed=0)
    norm.update(np.concatenate([envs[0].step(act)[0] for act in acts[:64]]))
    teacher = types.SimpleNamespace(policy=expert, norm=norm, config={"task": a.task})
    tmp = Path(tempfile.mkdtemp(prefix="imitation_speed_"))
    print(
        f"{a.robot} {a.task}: {cfg.num_envs} envs x {cfg.steps_per_iter} steps per iteration, "
        f"batch {cfg.batch_size}, lr {cfg.lr}, noise std {cfg.noise_std}, 1 epoch per iteration over "
        f"{a.dataset_iters} iterations' data ({a.dataset_iters * n} samples), {a.rounds} rounds"
    )

    # (a) the ceiling: random actions, and a replay of the last collection's own actions from
    # its start state (the same physics work: a standing robot is not a flailing one)
    def ceiling() -> None:
        for act in acts:
            envs[0].step(act)

    last: dict = {}

    def replay() -> None:
        envs[5].set_state(last["state"])
        for act in last["actions"]:
            envs[5].step(act)

    # (b) collection: a Dagger past its first (expert) iteration, so that the student acts
    collector = Dagger(teacher, robot, envs[1], cfg, 0, tmp / "collect")
    env_step = envs[1].step

    def recording_step(action):
        last["actions"].append(np.array(action, copy=True))
        return env_step(action)

    envs[1].step = recording_step

    def collect() -> None:
        last.update(state=envs[1].get_state(), actions=[])
        collector.collect()
        collector.iteration += 1  # what iterate does after it

    # (c) the epoch, on a dataset the real collection aggregated
    trainer = Dagger(teacher, robot, envs[2], cfg, 1, tmp / "train")
    for _ in range(a.dataset_iters):
        trainer.collect()
        trainer.iteration += 1
    val_obs, val_act = expert_dataset(envs[3], expert, norm, cfg.val_episodes, 7_919, cfg.clip_labels)

    # (d) PPO's update of the same kind of policy on as many samples, minibatches as large
    ppo_cfg = PPOConfig(
        total_steps=n * (a.rounds + 2),
        num_envs=cfg.num_envs,
        num_steps=cfg.steps_per_iter,
        minibatches=n // cfg.batch_size,
        epochs=a.dataset_iters,
    )
    ppo = PPO(envs[4], build_policy(policy_config("modular", envs[4], cfg.net)), ppo_cfg)
    ppo._reset()
    ppo_rollout, _ = ppo.collect()

    runs = {
        "collect": (timed(collect), n),  # first: the replay's warm-up replays its warm-up
        "ceiling (no policy)": (timed(ceiling), n),
        "ceiling (replay)": (timed(replay), n),
        "epoch": (timed(trainer.train), a.dataset_iters * n),
        "validate": (timed(lambda: nll(trainer.student, val_obs, val_act)), len(val_obs)),
        "PPO update": (timed(lambda: ppo.update(ppo_rollout)), ppo_cfg.epochs * ppo_cfg.batch_size),
    }
    for run, _ in runs.values():  # warm-up
        run()
    names = list(runs)
    secs: dict[str, list[tuple[float, float]]] = {name: [] for name in names}
    for r in range(a.rounds):
        for name in names[r % len(names) :] + names[: r % len(names)]:
            secs[name].append(runs[name][0]())
        print(
            f"round {r + 1}/{a.rounds}: "
            + ", ".join(f"{k} {1000 * v[-1][0]:.0f} ms" for k, v in secs.items()),
            flush=True,
        )
    report(secs, {k: v[1] for k, v in runs.items()})


def report(secs: dict[str, list[tuple[float, float]]], samples: dict[str, int]) -> None:
    """Wall-clock medians and ratios; the CPU column is the process's CPU time (every thread's,
    the physics threads' included): where it nears the wall time x 2 the run had both cores,
    where it nears the wall time, one."""
    cpu = {k: np.array(v)[:, 1] for k, v in secs.items()}
    s = {k: np.array(v)[:, 0] for k, v in secs.items()}
    print("\n| step | samples | ms (median) | us per sample | CPU ms | ratio (median over rounds; range) |")
    print("| --- | --- | --- | --- | --- | --- |")
    ratios = {
        "collect": ("ceiling time / collect time", s["ceiling (no policy)"] / s["collect"]),
        "ceiling (replay)": ("its time / collect time", s["ceiling (replay)"] / s["collect"]),
        "epoch": ("epoch time / PPO update time", s["epoch"] / s["PPO update"]),
    }
    for name, t in s.items():
        label, r = ratios.get(name, ("", None))
        ratio = f"**{np.median(r):.2f}** ({label}; {r.min():.2f}-{r.max():.2f})" if r is not None else ""
        print(
            f"| {name} | {samples[name]} | {1000 * np.median(t):.0f} | "
            f"{1e6 * np.median(t) / samples[name]:.1f} | {1000 * np.median(cpu[name]):.0f} | {ratio} |"
        )
    collect, replay, epoch = (ratios[k][1] for k in ("collect", "ceiling (replay)", "epoch"))
    print(
        f"\ncollection at {np.median(collect):.2f} of the ceiling's rate (target >= 0.5; "
        f"{np.median(replay):.2f} of the replay's); the epoch takes {np.median(epoch):.2f}x PPO's "
        "update on as many samples (target <= 1)"
    )


if __name__ == "__main__":
    main()
