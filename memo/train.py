"""`memo train`: PPO of an MLP, modular or graph policy on one robot, from scratch, into a run
directory (the expert, the RL (MLP) / RL (Modular) baselines, and the NerveNet / MetaMorph
baselines' source training: docs/BASELINES.md)."""

from __future__ import annotations

from pathlib import Path

from memo.envs import load_robot, make_env, new_env_options, robot_family
from memo.errors import RunError
from memo.networks import KINDS, NetConfig, build_policy, policy_config
from memo.ppo import PPO, PPOConfig
from memo.runs import RunDir, RunSpec, check_same_robot, checkpoint_state, run_ppo, start_or_resume


def train(
    robot_path: str | Path,
    task: str,
    policy: str,
    out: str | Path,
    ppo: PPOConfig,
    seed: int = 0,
    net: NetConfig | None = None,
    resume: bool = False,
    env_options: dict | None = None,
    show_progress: bool = True,
) -> RunDir:
    """PPO from scratch. Returns the run."""
    if policy not in KINDS:
        raise RunError(f"unknown policy {policy!r}; expected one of {', '.join(KINDS)}")
    robot = load_robot(robot_path)
    run = RunDir.open(out, resume)
    if resume:
        spec = RunSpec.from_dict(run.read_config())
        check_same_robot(spec, robot, run)
        if spec.task != task:
            raise RunError(f"{run.path} was trained on task {spec.task!r}, not {task!r}")
        spec.ppo.total_steps = max(ppo.total_steps, spec.ppo.total_steps)
    else:
        options = new_env_options(env_options)
        spec = RunSpec(
            "train",
            str(robot_path),
            robot.name,
            robot_family(robot),
            task,
            policy,
            seed,
            ppo,
            net or NetConfig(),
            options,
        )
    env = make_env(robot, spec.task, spec.ppo.num_envs, spec.seed, spec.env_options)
    pcfg = policy_config(spec.policy, env, spec.net)
    trainer = PPO(env, build_policy(pcfg), spec.ppo, seed=spec.seed)
    start_or_resume(run, trainer, spec, pcfg, robot, resume)
    label = f"train {robot.name} {spec.policy}"
    run_ppo(run, trainer, lambda: checkpoint_state(trainer, spec, pcfg, robot), resume, label, show_progress)
    return run
