"""PPO env steps/s end to end on one robot: memo's trainer against stable-baselines3, and both
against the env's raw rate.

    .venv/bin/python benchmarks/train_speed.py [--robot robots/centipede-12.yaml] [--rounds 8]
        [--only ceiling mlp sb3-batched ...] [--skip-sb3]

Every contestant runs the same rollout (num_envs x num_steps env steps per iteration, default
8 x 256 = 2048) and is timed from outside: the wall clock around one iteration's call.

  ceiling        the batched env stepping random actions, no policy (its physics threads: memo's)
  mlp            memo's MLP policy, minibatch 512 (--minibatches 4)
  modular        memo's modular policy, minibatch 512
  modular-mb64   memo's modular policy, minibatch 64 (32 minibatches, the reference code's)
  transfer       memo transfer: the modular policy with its module networks loaded from
                 --transfer-from and frozen (requires_grad False, memo/transfer.py's
                 load_modules), the master and critic trained; minibatch 64
  sb3-gym        stable-baselines3 PPO, MlpPolicy, on `make_vec_env` of the Gymnasium env: SB3's
                 usual path, N single envs (each a 1-env BatchedEnv on 1 physics thread) in a
                 DummyVecEnv with Monitor
  sb3-batched    stable-baselines3 PPO, MlpPolicy, on morphogen.envs.sb3's VecEnv over one
                 BatchedEnv (memo's physics threads): trainer against trainer, same env

memo's rows go through `memo train`'s own per-update code (memo.runs.lifecycle.one_update, the
body of run_ppo's loop: iterate, metrics.csv + TensorBoard row, latest.pt checkpoint) in a
temporary run directory made by start_or_resume; only the progress bar is left out. SB3's
rows time `learn(num_envs * num_steps)` calls (its logger and callback set-up included; what
that costs is printed). memo MLP and SB3 share the hyperparameters (n_steps, minibatch, 10
epochs, gamma, lambda, lr, clip, max_grad_norm, 64x64 tanh actor and critic, log-std 0); the
differences that remain are printed with the results.

All rows are built and warmed up (one iteration each), then timed in rounds: each round runs one
iteration of every row, in an order that rotates, so a slow spell of this shared machine hits
all of them alike. Reported: the median rate over rounds, and medians of per-round ratios.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

ROOT = Path(__file__).resolve().parents[1]
# stable-baselines3 runs with torch's own default (a process to itself would have it); memo's
# trainer sets its threads itself (PPOConfig.collect_threads / update_threads).
TORCH_DEFAULT_THREADS = torch.get_num_threads()
HIDDEN = (64, 64)  # memo's NetConfig default and SB3's MlpPolicy default; passed to both explicitly
PPO_SHARED = dict(epochs=10, gamma=0.995, gae_lambda=0.95, lr=3e-4, clip=0.2, max_grad_norm=0.5)
ROWS = (
    "ceiling", "mlp", "modular", "modular-mb64", "modular-mb64-plain", "transfer", "sb3-gym", "sb3-batched"
)  # fmt: skip
REF_MINIBATCHES = 32  # the reference code's: 8 x 256 / 32 = minibatch 64
DIFFERENCES = """\
Known differences between memo MLP and SB3 PPO (same sizes and hyperparameters otherwise):
  - memo normalises observations (running mean/std) and scales rewards (running std of the
    discounted return); SB3 does neither (no VecNormalize);
  - memo clips the value loss (max of clipped and unclipped error, 0.2) and normalises the
    advantages over the whole rollout; SB3 leaves the value loss unclipped (clip_range_vf None)
    and normalises advantages per minibatch;
  - memo decays the lr linearly over an 8M-step horizon (~3e-4 throughout a short run); SB3's is constant;
  - memo steps the critic's backward on a second thread when the env has 2 physics threads, and
    uses 1 torch thread for collection and update; SB3 uses torch's default thread count.
"""


@dataclass
class Contestant:
    label: str
    run: Callable[[], float]  # one iteration; returns its wall-clock seconds
    splits: list[dict] = field(default_factory=list)  # memo: collect_s, update_s, wall per call
    close: Callable[[], None] = lambda: None


def wall(fn: Callable[[], object]) -> Callable[[], float]:
    def run() -> float:
        t = time.perf_counter()
        fn()
        return time.perf_counter() - t

    return run


# -- contestants -------------------------------------------------------------------------------
def ceiling(robot: str, task: str, num_envs: int, num_steps: int) -> Contestant:
    """One rollout's worth of batched env steps with random actions, no policy."""
    from memo.envs import load_robot, make_env

    env = make_env(load_robot(robot), task, num_envs, 0)  # memo's physics threads ($MEMO_THREADS)
    env.reset()
    acts = np.random.default_rng(0).uniform(-1, 1, (num_steps, num_envs, env.act_dim))

    def run() -> None:
        for a in acts:
            env.step(a)

    label = f"ceiling: batched env, random actions, no policy ({env.nthread} physics threads)"
    return Contestant(label, wall(run))


def memo_run(
    robot_path: str,
    task: str,
    policy: str,
    num_envs: int,
    num_steps: int,
    minibatches: int,
    total_steps: int,
    workdir: Path,
    transfer_from: str | None = None,
) -> Contestant:
    """memo train's (or memo transfer's) set-up and per-update code, in a fresh run directory;
    each call is one `one_update` (collect + update + metrics row + checkpoint)."""
    from memo.envs import TASK_DEFAULTS, load_robot, make_env, new_env_options, robot_family
    from memo.networks import NetConfig, build_policy, policy_config
    from memo.ppo import PPO, PPOConfig
    from memo.runs import Metrics, RunDir, RunSpec, checkpoint_state, start_or_resume
    from memo.runs.lifecycle import one_update
    from morphogen.tasks import get_task

    robot = load_robot(robot_path)
    kind = get_task(task).kind
    cfg = PPOConfig(
        total_steps=total_steps,
        num_envs=num_envs,
        num_steps=num_steps,
        minibatches=minibatches,
        epochs=PPO_SHARED["epochs"],
        gamma=PPO_SHARED["gamma"],
        gae_lambda=PPO_SHARED["gae_lambda"],
        lr=PPO_SHARED["lr"],
        clip=PPO_SHARED["clip"],
        max_grad_norm=PPO_SHARED["max_grad_norm"],
    )
    assert NetConfig().hidden == HIDDEN, "memo's default MLP changed: update HIDDEN"
    net = NetConfig(hidden=HIDDEN, master_dim=TASK_DEFAULTS[kind]["master_dim"])
    options, extra, stage = new_env_options({"local_frame": "module"}), {}, "train"
    torch.manual_seed(0)  # network initialisation, as `memo train` seeds it
    mb = num_envs * num_steps // minibatches
    if transfer_from is None:
        env = make_env(robot, task, num_envs, 0, options)
        pcfg = policy_config(policy, env, net)
        trainer = PPO(env, build_policy(pcfg), cfg, seed=0)
        label = f"memo PPO {policy} (minibatch {mb})"
    else:
        trainer, pcfg, net, options, extra, source = _transfer_trainer(
            robot, task, num_envs, cfg, net, options, transfer_from
        )
        stage, policy = "transfer", "modular"
        label = f"memo transfer: modular, modules frozen ({source}), master + critic trained (minibatch {mb})"
    spec = RunSpec(
        stage, str(robot_path), robot.name, robot_family(robot), task, policy, 0, cfg, net, options, extra
    )
    run = RunDir.open(workdir / f"{stage}-{policy}-mb{mb}", resume=False)
    start_or_resume(run, trainer, spec, pcfg, robot, resume=False)
    metrics = Metrics(run)  # as run_ppo opens it for a fresh run

    def state_fn():
        return checkpoint_state(trainer, spec, pcfg, robot)

    out = Contestant(label, lambda: 0.0, close=metrics.close)

    def timed() -> float:
        t = time.perf_counter()
        row = one_update(run, trainer, metrics, state_fn)
        elapsed = time.perf_counter() - t
        out.splits.append({"collect": row["collect_s"], "update": row["update_s"], "wall": elapsed})
        return elapsed

    out.run = timed
    return out


def plain_ops(contestant: Contestant) -> Contestant:
    """The same run with the modular policy in plain torch ops (memo.networks.modular's
    reference_forward: the module networks as separate autograd ops, not the fused stack)."""
    from memo.networks.modular import reference_forward

    fused_run = contestant.run

    def run() -> float:
        with reference_forward():
            return fused_run()

    contestant.run = run
    contestant.label += ", plain torch ops (no fused module stack)"
    return contestant


def _transfer_trainer(robot, task, num_envs, cfg, net, options, transfer_from: str):
    """memo transfer's set-up (memo/transfer.py): the pretrained run's module networks loaded
    and frozen, a fresh master, critic and normaliser, log-std -1.0 learned. Without a fitting
    pretrained run (another body plan): fresh module networks, frozen the same way."""
    from memo.envs import make_env
    from memo.errors import RunError
    from memo.networks import NetConfig, build_policy, policy_config
    from memo.ppo import PPO
    from memo.runs import load_run_checkpoint
    from memo.transfer import TransferConfig, load_modules, shared_types, transfer_normalizer

    tcfg = TransferConfig()
    src = None
    try:
        src = load_run_checkpoint(
            ROOT / transfer_from if not Path(transfer_from).is_absolute() else transfer_from
        )
        src_cfg = src.policy_config
        net = NetConfig(
            hidden=net.hidden,
            master_dim=src_cfg.master_dim,
            module_hidden=src_cfg.module_hidden,
            log_std_init=tcfg.log_std,
        )
        options = src.config["env_options"]
    except RunError as err:
        print(f"note: transfer row without pretrained modules ({err})")
        net = NetConfig(hidden=net.hidden, master_dim=net.master_dim, log_std_init=tcfg.log_std)
    env = make_env(robot, task, num_envs, 0, options)
    pcfg = policy_config("modular", env, net)
    policy = build_policy(pcfg)
    norm, source, load = None, "fresh module networks", []
    if src is not None:
        try:
            load, _ = shared_types(src.policy_config, pcfg, train_missing=False)
        except RunError as err:
            print(f"note: {transfer_from} does not fit {robot.name} ({err}); fresh module networks, frozen")
            load = []
        if load:
            load_modules(policy, src.checkpoint["policy"], load, freeze=True)
            norm = transfer_normalizer(src.norm, src.policy_config, pcfg, load, tcfg.normalizer, freeze=True)
            source = f"from {transfer_from}"
    if not load:
        for p in policy.modules_by_type.parameters():
            p.requires_grad_(False)
    with torch.no_grad():
        policy.log_std.fill_(tcfg.log_std)
    policy.log_std.requires_grad_(tcfg.log_std_mode == "learned")
    trained = sum(p.numel() for p in policy.parameters() if p.requires_grad)
    frozen = sum(p.numel() for p in policy.parameters() if not p.requires_grad)
    print(f"transfer row: {trained} trained parameters, {frozen} frozen (module networks)")
    trainer = PPO(env, policy, cfg, seed=0, norm=norm)
    extra = {"from": str(transfer_from), **tcfg.to_dict(), "loaded_types": load}
    return trainer, pcfg, net, options, extra, source


def sb3(venv, label: str, num_envs: int, num_steps: int, minibatch: int) -> Contestant:
    """One PPO iteration of stable-baselines3 (a `learn(num_envs * num_steps)` call) at the
    shared hyperparameters, with memo's 64x64 tanh actor and critic."""
    from stable_baselines3 import PPO as SB3PPO
    from stable_baselines3.common.callbacks import BaseCallback

    model = SB3PPO(
        "MlpPolicy",
        venv,
        n_steps=num_steps,
        batch_size=minibatch,
        n_epochs=PPO_SHARED["epochs"],
        gamma=PPO_SHARED["gamma"],
        gae_lambda=PPO_SHARED["gae_lambda"],
        learning_rate=PPO_SHARED["lr"],
        clip_range=PPO_SHARED["clip"],
        max_grad_norm=PPO_SHARED["max_grad_norm"],
        ent_coef=0.0,
        vf_coef=0.5,
        policy_kwargs=dict(
            net_arch=dict(pi=list(HIDDEN), vf=list(HIDDEN)),
            activation_fn=torch.nn.Tanh,
            ortho_init=True,
            log_std_init=0.0,
        ),
        seed=0,
        verbose=0,
        device="cpu",
    )

    class RolloutStart(BaseCallback):  # for information: learn()'s set-up before the rollout
        def _on_rollout_start(self) -> None:
            self.t = time.perf_counter()

        def _on_step(self) -> bool:
            return True

    mark = RolloutStart()
    out = Contestant(label, lambda: 0.0, close=venv.close)

    def run() -> float:
        torch.set_num_threads(TORCH_DEFAULT_THREADS)
        t = time.perf_counter()
        model.learn(num_envs * num_steps, reset_num_timesteps=False, callback=mark)
        end = time.perf_counter()
        out.splits.append({"setup": mark.t - t, "wall": end - t})
        return end - t

    out.run = run
    return out


def sb3_gym(robot: str, task: str, num_envs: int, num_steps: int, minibatch: int) -> Contestant:
    from stable_baselines3.common.env_util import make_vec_env

    import morphogen  # noqa: F401  (registers morphogen/Locomotion-v0)
    from morphogen.tasks import get_task

    gym_id = "morphogen/Grasp-v0" if get_task(task).kind == "grasp" else "morphogen/Locomotion-v0"
    venv = make_vec_env(gym_id, n_envs=num_envs, seed=0, env_kwargs={"robot": robot, "task": task})
    threads = {e.unwrapped.env.nthread for e in venv.envs}  # each Gymnasium env's BatchedEnv
    label = f"sb3 PPO mlp, single-env gym vec ({'/'.join(map(str, sorted(threads)))} physics thread each)"
    return sb3(venv, label, num_envs, num_steps, minibatch)


def sb3_batched(robot: str, task: str, num_envs: int, num_steps: int, minibatch: int) -> Contestant:
    from memo.envs import physics_threads
    from morphogen.envs.sb3 import make_sb3_vec_env

    venv = make_sb3_vec_env(robot, task=task, num_envs=num_envs, seed=0, nthread=physics_threads())
    label = f"sb3 PPO mlp, BatchedVecEnv ({venv.env.nthread} physics threads)"
    return sb3(venv, label, num_envs, num_steps, minibatch)


# -- the run -------------------------------------------------------------------------------------
def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", default="robots/centipede-12.yaml")
    ap.add_argument("--task", default="locomotion-frozen")
    ap.add_argument("--num-envs", type=int, default=8)
    ap.add_argument("--num-steps", type=int, default=256)
    ap.add_argument(
        "--minibatches", type=int, default=4, help="mlp, modular, sb3: 8 x 256 / 4 = minibatch 512"
    )
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument(
        "--total-steps",
        type=int,
        default=1_000_000,
        help="memo runs' budget (memo train's default): sets how often a milestone checkpoint is written",
    )
    ap.add_argument("--transfer-from", default="pretrained/centipede-6", help="modules for the transfer row")
    ap.add_argument(
        "--only", nargs="+", choices=ROWS, metavar="ROW", help=f"rows to run, of {', '.join(ROWS)}"
    )
    ap.add_argument("--skip-sb3", action="store_true", help="leave out the sb3-gym and sb3-batched rows")
    a = ap.parse_args()
    rows = [r for r in (a.only or ROWS) if not (a.skip_sb3 and r.startswith("sb3"))]
    n, T = a.num_envs, a.num_steps
    mb, mb_ref = n * T // a.minibatches, n * T // REF_MINIBATCHES
    print(
        f"{a.robot} {a.task}: {n} envs x {T} steps per iteration, 10 epochs, minibatch {mb} "
        f"(modular-mb64, transfer: {mb_ref}), {a.rounds} rounds; torch default threads "
        f"{TORCH_DEFAULT_THREADS}"
    )
    with tempfile.TemporaryDirectory(prefix="train_speed-") as tmp:
        work = Path(tmp)
        (work / "plain").mkdir()
        builders = {
            "ceiling": lambda: ceiling(a.robot, a.task, n, T),
            "mlp": lambda: memo_run(a.robot, a.task, "mlp", n, T, a.minibatches, a.total_steps, work),
            "modular": lambda: memo_run(a.robot, a.task, "modular", n, T, a.minibatches, a.total_steps, work),
            "modular-mb64": lambda: memo_run(
                a.robot, a.task, "modular", n, T, REF_MINIBATCHES, a.total_steps, work
            ),
            "modular-mb64-plain": lambda: plain_ops(
                memo_run(a.robot, a.task, "modular", n, T, REF_MINIBATCHES, a.total_steps, work / "plain")
            ),
            "transfer": lambda: memo_run(
                a.robot, a.task, "modular", n, T, REF_MINIBATCHES, a.total_steps, work, a.transfer_from
            ),
            "sb3-gym": lambda: sb3_gym(a.robot, a.task, n, T, mb),
            "sb3-batched": lambda: sb3_batched(a.robot, a.task, n, T, mb),
        }
        runs = {r: builders[r]() for r in rows}
        try:
            for c in runs.values():  # warm-up: allocations, compilation, first normaliser update
                c.run()
            for c in runs.values():
                c.splits.clear()
            times: dict[str, list[float]] = {r: [] for r in rows}
            for k in range(a.rounds):
                for r in rows[k % len(rows) :] + rows[: k % len(rows)]:
                    times[r].append(runs[r].run())
                print(
                    f"round {k + 1}/{a.rounds}: "
                    + ", ".join(f"{r} {n * T / times[r][-1]:.0f}" for r in rows),
                    flush=True,
                )
        finally:
            for c in runs.values():
                c.close()
    report(runs, times, n * T, mb, mb_ref)


def report(
    runs: dict[str, Contestant], times: dict[str, list[float]], steps: int, mb: int, mb_ref: int
) -> None:
    rates = {r: steps / np.array(t) for r, t in times.items()}

    def vs(r: str, ref: str) -> str:
        return f"{np.median(rates[r] / rates[ref]):.2f}" if ref in rates else "-"

    print("\nsteps/s: medians over rounds of wall-clock rates; ratios: medians of per-round ratios.")
    print("collect / update ms: memo's own timers (for information); rest = wall - collect - update")
    print("(memo: metrics row + checkpoint; sb3: learn()'s set-up before the rollout is in setup).\n")
    print("| contestant | steps/s | /ceiling | /sb3-batched | collect ms | update ms | rest ms |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    for r, c in runs.items():
        split = _median_split(c.splits)
        if "collect" in split:
            cols = f"{split['collect']:.0f} | {split['update']:.0f} | {split['rest']:.0f}"
        elif "setup" in split:
            cols = f"- | - | setup {split['setup']:.1f}"
        else:
            cols = "- | - | -"
        print(
            f"| {c.label} | {np.median(rates[r]):.0f} | {vs(r, 'ceiling')} | {vs(r, 'sb3-batched')} | {cols} |"
        )

    def ratio(a_row: str, a_key: str, b_row: str, b_key: str) -> str:
        if a_row not in runs or b_row not in runs:
            return "-"
        a_vals = np.array([s[a_key] for s in runs[a_row].splits])
        b_vals = np.array([s[b_key] for s in runs[b_row].splits])
        return f"{np.median(a_vals / b_vals):.2f}"

    print("\nmemo's split (medians of per-round ratios, memo's collect/update timers):")
    for text, args in (
        (f"modular update / MLP update (both minibatch {mb})", ("modular", "update", "mlp", "update")),
        ("modular collection / MLP collection", ("modular", "collect", "mlp", "collect")),
        (
            f"modular update, minibatch {mb_ref} / MLP update, minibatch {mb}",
            ("modular-mb64", "update", "mlp", "update"),
        ),
        (
            f"transfer update (minibatch {mb_ref}) / MLP update (minibatch {mb})",
            ("transfer", "update", "mlp", "update"),
        ),
        (
            f"transfer update / modular update (both minibatch {mb_ref})",
            ("transfer", "update", "modular-mb64", "update"),
        ),
        (
            "fused module stack / plain ops, update at minibatch 64",
            ("modular-mb64", "update", "modular-mb64-plain", "update"),
        ),
    ):
        print(f"  {text}: {ratio(*args)}")
    print()
    print(DIFFERENCES, end="")


def _median_split(splits: list[dict]) -> dict[str, float]:
    if not splits:
        return {}
    out = {k: 1000 * float(np.median([s[k] for s in splits])) for k in splits[0]}
    if "collect" in out:
        out["rest"] = 1000 * float(np.median([s["wall"] - s["collect"] - s["update"] for s in splits]))
    return out


if __name__ == "__main__":
    main()
