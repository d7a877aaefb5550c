"""The `memo` command line: parses arguments and calls the library, nothing more."""

from __future__ import annotations

import re
from pathlib import Path

import typer
from rich.console import Console
from rich.markup import escape

from memo.errors import RunError

app = typer.Typer(add_completion=False, no_args_is_help=True, help="MeMo: pretrain modules, transfer them.")
console = Console(stderr=True)


def _fail(err: Exception) -> None:
    # soft_wrap: no line breaks inside the message, whose paths must stay copyable (and greppable:
    # a hard wrap at the terminal width split "already holds a run" under a long tmp path).
    console.print(f"[red]error:[/red] {escape(str(err))}", soft_wrap=True, highlight=False)
    raise typer.Exit(1)


def _ppo(
    task,
    steps,
    num_envs,
    num_steps,
    minibatches,
    epochs,
    lr,
    lr_horizon=None,
    value_clip=True,
    adv_norm="batch",
    obs_norm_update="step",
    target_kl=None,
):
    """The PPO config of a run on `task`; lr_horizon None: the reference's for the task."""
    from memo.ppo import PPOConfig

    lr_horizon = _task_default(task, "lr_horizon", lr_horizon)
    try:
        return PPOConfig(
            total_steps=steps,
            num_envs=num_envs,
            num_steps=num_steps,
            minibatches=minibatches,
            epochs=epochs,
            lr=lr,
            lr_horizon_steps=lr_horizon or None,
            clip_value_loss=value_clip,
            adv_norm=adv_norm,
            obs_norm_update=obs_norm_update,
            target_kl=target_kl,
        )
    except ValueError as err:
        raise RunError(_as_flags(str(err))) from None


# PPOConfig's field names as the command line spells them, for its errors
PPO_FLAGS = {
    "total_steps": "--steps",
    "num_envs": "--num-envs",
    "num_steps": "--num-steps",
    "minibatches": "--minibatches",
    "epochs": "--epochs",
    "lr_horizon_steps": "--lr-horizon",
    "target_kl": "--target-kl",
    "lr": "--lr",
}


def _as_flags(message: str) -> str:
    """A PPOConfig error in the flags the user typed: 'total_steps (100) ...' -> '--steps (100) ...'."""
    return re.sub(r"\b(" + "|".join(PPO_FLAGS) + r")\b", lambda m: PPO_FLAGS[m.group(1)], message)


def _net(
    hidden: str,
    master_dim: int,
    master_input: str = "full",
    critic_input: str = "full",
    master_noise: float = 0.0,
    nervenet_update: str = "conv",
):
    import math

    from memo.networks import NetConfig
    from memo.networks.graph import UPDATES

    _check_choice("--master-input", master_input, INPUT_CHOICES)
    _check_choice("--critic-input", critic_input, INPUT_CHOICES)
    _check_choice("--nervenet-update", nervenet_update, UPDATES)
    if not (master_noise >= 0 and math.isfinite(master_noise)):
        raise RunError(f"--master-noise must be a finite number >= 0, got {master_noise}")
    try:
        layers = None if hidden == "reference" else tuple(int(h) for h in hidden.split(","))
    except ValueError:
        raise RunError(
            f"--hidden must be 'reference' or comma-separated widths such as 64,64, got {hidden!r}"
        ) from None
    return NetConfig(
        hidden=layers,
        master_dim=master_dim,
        master_input=master_input,
        critic_input=critic_input,
        master_noise=master_noise,
        nervenet_update=nervenet_update,
    )


def _env_options(broken_joints: str, **options) -> dict:
    """Env options of a new run: those given, plus the broken joints when any are named."""
    joints = [j.strip() for j in broken_joints.split(",") if j.strip()]
    return {**options, **({"broken_joints": joints} if joints else {})}


def _check_choice(flag: str, value: str, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise RunError(f"{flag} must be one of {' | '.join(choices)}, got {value!r}")


def _task_default(task: str, key: str, value):
    """`value` if the user gave it, else the reference code's value for the task's kind."""
    from memo.envs import task_defaults

    return value if value is not None else task_defaults(task)[key]


INPUT_CHOICES = ("full", "global")


STEPS = typer.Option(1_000_000, min=1, help="total env steps")
NUM_ENVS = typer.Option(8, min=1, help="parallel envs")
NUM_STEPS = typer.Option(2048, min=1, help="steps per env per rollout")
MINIBATCHES = typer.Option(32, min=1, help="minibatches per epoch")
EPOCHS = typer.Option(10, min=1, help="PPO epochs per rollout")
LR = typer.Option(3e-4, help="Adam learning rate (linearly decayed)")
LR_HORIZON = typer.Option(
    None,
    help="env steps at which the linear lr decay reaches 0; 0: the end of this run (default: the "
    "reference's for the task: 8M for locomotion, 0 for grasping)",
)
VALUE_CLIP = typer.Option(True, "--value-clip/--no-value-clip", help="clip the value loss (reference: on)")
ADV_NORM = typer.Option(
    "batch", help="advantage normalisation over the whole rollout (reference) | minibatch"
)
OBS_NORM_UPDATE = typer.Option(
    "step",
    help="observation statistics take in each step's observations as they arrive (the "
    "reference's VecNormalize) | rollout: each rollout's after it (this project's before 2026-12-15)",
)
TARGET_KL = typer.Option(
    None,
    help="end each PPO update at the first minibatch whose approx. KL from the rollout's policy "
    "exceeds 1.5 x this (Stable-Baselines3's target_kl; default: none, every epoch runs, as the reference)",
)
MASTER_INPUT = typer.Option(
    "full", help="modular: the master reads the full observation (reference) | global"
)
CRITIC_INPUT = typer.Option(
    "full", help="modular: the critic reads the full observation (reference) | global"
)
LOCAL_FRAME = typer.Option(
    None,
    help="joint local obs: module (world rotation, position from the module's first joint) | "
    "module-relative (the rotation relative to that joint's body too) | root (default: the "
    "reference's for the task: module for locomotion, module-relative for grasping)",
)
BROKEN_JOINTS = typer.Option(
    "", help="comma-separated actuated joint names whose motor has no effect (a damaged robot)"
)
SEED = typer.Option(0, min=0, help="seed of envs, sampling and initialisation")
RESUME = typer.Option(False, "--resume", help="continue the run in --out where it stopped")
QUIET = typer.Option(False, "--quiet", help="no progress bar")


@app.command()
def train(
    robot: Path = typer.Argument(..., help="robot YAML"),
    task: str = typer.Option("locomotion-frozen"),
    policy: str = typer.Option("mlp", help="mlp | modular | nervenet | metamorph (docs/BASELINES.md)"),
    steps: int = STEPS,
    out: Path = typer.Option(..., help="run directory"),
    num_envs: int = NUM_ENVS,
    num_steps: int = NUM_STEPS,
    minibatches: int = MINIBATCHES,
    epochs: int = EPOCHS,
    lr: float = LR,
    lr_horizon: int = LR_HORIZON,
    value_clip: bool = VALUE_CLIP,
    adv_norm: str = ADV_NORM,
    obs_norm_update: str = OBS_NORM_UPDATE,
    target_kl: float | None = TARGET_KL,
    hidden: str = typer.Option(
        "64,64",
        help="mlp: the actor's and critic's widths, or 'reference' (obs -> D -> L x D -> actions, "
        "critic D x D: the reference's expert; docs/MEMO.md item 12, which says why it is not the default)",
    ),
    master_dim: int = typer.Option(None, help="modular: master width D (default: 128 locomotion, 64 grasp)"),
    master_input: str = MASTER_INPUT,
    critic_input: str = CRITIC_INPUT,
    master_noise: float = typer.Option(
        0.0,
        help="modular: std of the Gaussian noise on the master output in PPO's rollouts and update, "
        "never at evaluation (the ablation 'noise during RL'; imitation's is 1.0)",
    ),
    nervenet_update: str = typer.Option(
        "conv",
        help="nervenet: the propagation's update, 'conv' (NerveNet-Conv, the MeMo paper's baseline) or "
        "'gru' (NerveNet's own; docs/BASELINES.md)",
    ),
    local_frame: str = LOCAL_FRAME,
    broken_joints: str = BROKEN_JOINTS,
    seed: int = SEED,
    resume: bool = RESUME,
    quiet: bool = QUIET,
):
    """PPO from scratch: the expert (mlp) or the RL (Modular) baseline (modular)."""
    import torch

    from memo import train as lib
    from memo.networks import KINDS

    try:
        _check_choice("--policy", policy, KINDS)
        if master_noise and policy != "modular":
            raise RunError(f"--master-noise is for --policy modular (a {policy} policy has no master)")
        if nervenet_update != "conv" and policy != "nervenet":
            raise RunError(f"--nervenet-update is for --policy nervenet, not {policy}")
        torch.manual_seed(seed)  # network initialisation
        run = lib.train(
            robot,
            task,
            policy,
            out,
            _ppo(
                task,
                steps,
                num_envs,
                num_steps,
                minibatches,
                epochs,
                lr,
                lr_horizon,
                value_clip,
                adv_norm,
                obs_norm_update,
                target_kl,
            ),
            seed,
            _net(
                hidden,
                _task_default(task, "master_dim", master_dim),
                master_input,
                critic_input,
                master_noise,
                nervenet_update,
            ),
            resume,
            env_options=_env_options(
                broken_joints, local_frame=_task_default(task, "local_frame", local_frame)
            ),
            show_progress=not quiet,
        )
    except RunError as err:
        _fail(err)
    console.print(f"run in {run.path}")


def _imitation_cfg(
    task,
    iterations,
    steps_per_iter,
    num_envs,
    noise_std,
    ablation,
    val_episodes,
    lr=None,
    batch_size=None,
    master_dim=None,
    master_input="full",
    critic_input="full",
    penalty_form="reference",
    stochastic_rollouts=False,
    clip_labels=False,
    penalty_coef=None,
):
    """The imitation settings; lr, batch size and D not given are the reference's for `task`,
    the penalty's weight not given ImitationConfig's for the ablation."""
    from memo.imitation import ImitationConfig

    lr = _task_default(task, "imitation_lr", lr)
    batch_size = _task_default(task, "imitation_batch", batch_size)
    net = _net("64,64", _task_default(task, "master_dim", master_dim), master_input, critic_input)

    if ablation not in ABLATIONS:
        raise RunError(f"unknown ablation {ablation!r}; expected {' | '.join(ABLATIONS)}")
    coef = {}
    if penalty_coef is not None:
        if ablation not in ("l1", "l2", "jacobian"):
            raise RunError(
                f"--penalty-coef is the weight of --ablation l1 | l2 | jacobian, not of {ablation}"
            )
        coef = {"jacobian_coef" if ablation == "jacobian" else "penalty_coef": penalty_coef}
    try:
        return ImitationConfig(
            iterations=iterations,
            steps_per_iter=steps_per_iter,
            num_envs=num_envs,
            lr=lr,
            batch_size=batch_size,
            noise_std=0.0 if ablation != "none" else noise_std,
            penalty=ablation if ablation in ("l1", "l2", "jacobian") else "none",
            penalty_form=penalty_form,
            val_episodes=val_episodes,
            stochastic_rollouts=stochastic_rollouts,
            clip_labels=clip_labels,
            net=net,
            **coef,
        )
    except ValueError as err:
        raise RunError(str(err)) from None


def _expert_task(expert: Path) -> str:
    from memo.runs import RunDir

    return RunDir.existing(expert).read_config()["task"]


ITER = typer.Option(175, min=1, help="DAgger iterations")
SPI = typer.Option(256, min=1, help="steps per env per DAgger iteration")
IL_LR = typer.Option(None, help="Adam lr (default, the reference's: 2e-3 locomotion, 7e-3 grasp)")
IL_BATCH = typer.Option(None, help="batch size (default, the reference's: 1024 locomotion, 512 grasp)")
PENALTY_FORM = typer.Option("reference", help="l1/l2 ablations: reference (whole L*D vector) | per_module")
STOCHASTIC = typer.Option(
    False,
    "--stochastic-rollouts/--deterministic-rollouts",
    help="student samples when it acts (reference: no)",
)
CLIP_LABELS = typer.Option(
    False, "--clip-labels/--raw-labels", help="clip expert labels to [-1, 1] (reference: no)"
)
NOISE = typer.Option(1.0, help="std of the noise on the master output")
ABLATIONS = ("none", "no-noise", "l1", "l2", "jacobian")
ABLATION = typer.Option(
    "none",
    help="none | no-noise | l1 | l2 (penalty on the master signal, no noise) | jacobian (penalty on "
    "d(module actions)/d(master signal), no noise)",
)
PENALTY_COEF = typer.Option(
    None,
    help="weight of the ablation's penalty (default: 1e-3 for l1 / l2, 1.0 for jacobian; memo.imitation)",
)
VAL = typer.Option(50, min=1, help="held-out expert episodes for model selection")


@app.command()
def imitate(
    expert: Path = typer.Option(..., help="run directory of the expert (memo train)"),
    out: Path = typer.Option(..., help="run directory"),
    iterations: int = ITER,
    steps_per_iter: int = SPI,
    num_envs: int = NUM_ENVS,
    lr: float = IL_LR,
    batch_size: int = IL_BATCH,
    noise_std: float = NOISE,
    ablation: str = ABLATION,
    penalty_coef: float = PENALTY_COEF,
    penalty_form: str = PENALTY_FORM,
    val_episodes: int = VAL,
    master_dim: int = typer.Option(None, help="master width D (default: 128 locomotion, 64 grasp)"),
    master_input: str = MASTER_INPUT,
    critic_input: str = CRITIC_INPUT,
    stochastic_rollouts: bool = STOCHASTIC,
    clip_labels: bool = CLIP_LABELS,
    keep_dagger_data: bool = typer.Option(
        False, help="keep RUN/dagger/ (the aggregated dataset, needed only to resume) once finished"
    ),
    seed: int = SEED,
    resume: bool = RESUME,
    quiet: bool = QUIET,
):
    """DAgger with noise injection: the expert distilled into a modular policy."""
    import torch

    from memo import imitation as lib

    try:
        torch.manual_seed(seed)
        task = _expert_task(expert)
        cfg = _imitation_cfg(
            task,
            iterations,
            steps_per_iter,
            num_envs,
            noise_std,
            ablation,
            val_episodes,
            lr,
            batch_size,
            master_dim,
            master_input,
            critic_input,
            penalty_form,
            stochastic_rollouts,
            clip_labels,
            penalty_coef,
        )
        run = lib.imitate(
            expert, out, cfg, seed, resume, show_progress=not quiet, keep_dagger_data=keep_dagger_data
        )
    except RunError as err:
        _fail(err)
    console.print(f"run in {run.path} (best model: checkpoints/best.pt)")


@app.command()
def pretrain(
    robot: Path = typer.Argument(..., help="robot YAML"),
    task: str = typer.Option("locomotion-frozen"),
    out: Path = typer.Option(..., help="directory: OUT/expert and OUT/memo are the two runs"),
    steps: int = STEPS,
    num_envs: int = NUM_ENVS,
    num_steps: int = NUM_STEPS,
    minibatches: int = MINIBATCHES,
    iterations: int = ITER,
    steps_per_iter: int = SPI,
    noise_std: float = NOISE,
    ablation: str = ABLATION,
    val_episodes: int = VAL,
    local_frame: str = LOCAL_FRAME,
    seed: int = SEED,
    resume: bool = RESUME,
    quiet: bool = QUIET,
):
    """Train the expert into OUT/expert, then imitate it into OUT/memo (transfer from OUT/memo)."""
    import torch

    from memo import imitation
    from memo import train as lib
    from memo.runs import RunDir

    try:
        torch.manual_seed(seed)
        expert_dir, memo_dir = out / "expert", out / "memo"
        expert_done = resume and RunDir(expert_dir).has_checkpoint()
        lib.train(
            robot,
            task,
            "mlp",
            expert_dir,
            _ppo(task, steps, num_envs, num_steps, minibatches, 10, 3e-4),
            seed,
            None,
            expert_done,
            env_options={"local_frame": _task_default(task, "local_frame", local_frame)},
            show_progress=not quiet,
        )
        cfg = _imitation_cfg(task, iterations, steps_per_iter, num_envs, noise_std, ablation, val_episodes)
        memo_done = resume and RunDir(memo_dir).has_checkpoint()
        imitation.imitate(expert_dir, memo_dir, cfg, seed, memo_done, show_progress=not quiet)
    except RunError as err:
        _fail(err)
    console.print(f"expert in {out / 'expert'}, modules in {out / 'memo'}")


@app.command()
def transfer(
    from_run: Path = typer.Option(
        ..., "--from", help="run with modules (memo imitate, or train --policy modular)"
    ),
    to: Path = typer.Option(..., help="the new robot's YAML"),
    task: str = typer.Option("locomotion-frozen"),
    steps: int = STEPS,
    out: Path = typer.Option(..., help="run directory"),
    num_envs: int = NUM_ENVS,
    num_steps: int = typer.Option(256, help="steps per env per rollout (paper: 256 for 12 legs)"),
    minibatches: int = MINIBATCHES,
    epochs: int = EPOCHS,
    lr: float = LR,
    lr_horizon: int = LR_HORIZON,
    value_clip: bool = VALUE_CLIP,
    adv_norm: str = ADV_NORM,
    obs_norm_update: str = OBS_NORM_UPDATE,
    target_kl: float | None = TARGET_KL,
    fine_tune: bool = typer.Option(False, "--fine-tune", help="train the loaded modules too"),
    load_master: bool = typer.Option(
        False,
        "--load-master",
        help="load the pretrained master too: the same robot on a new task (the reference's "
        "locomotion task transfer, with --fine-tune)",
    ),
    train_missing: bool = typer.Option(False, "--train-missing", help="train types the pretrained run lacks"),
    log_std: float = typer.Option(-1.0, help="initial action log-std (paper: -1.0)"),
    log_std_mode: str = typer.Option("learned", help="learned from --log-std (reference) | fixed at it"),
    normalizer: str = typer.Option(
        "fresh",
        help="fresh running statistics (reference) | pooled: the source's local statistics, frozen | "
        "source: the source's statistics mapped onto the new robot, updated (for --fine-tune)",
    ),
    master_input: str = MASTER_INPUT,
    critic_input: str = CRITIC_INPUT,
    broken_joints: str = BROKEN_JOINTS,
    zero_shot_episodes: int = typer.Option(
        8, min=0, help="deterministic episodes of the loaded policy before any training (0: skip)"
    ),
    seed: int = SEED,
    resume: bool = RESUME,
    quiet: bool = QUIET,
):
    """Load the pretrained modules into the new robot's policy, freeze them, train a new master
    (or, on the train robot and a new task, --load-master --fine-tune: the whole policy trains)."""
    import torch

    from memo import transfer as lib

    try:
        if not from_run.is_dir():  # before the budget's checks: the first thing to get right
            raise RunError(f"--from {from_run}: no run directory there (a run of memo imitate or memo train)")
        torch.manual_seed(seed)
        _check_choice("--master-input", master_input, INPUT_CHOICES)
        _check_choice("--critic-input", critic_input, INPUT_CHOICES)
        cfg = lib.TransferConfig(
            fine_tune=fine_tune,
            load_master=load_master,
            train_missing=train_missing,
            log_std=log_std,
            log_std_mode=log_std_mode,
            normalizer=normalizer,
            master_input=master_input,
            critic_input=critic_input,
            zero_shot_episodes=zero_shot_episodes,
        )
        run = lib.transfer(
            from_run,
            to,
            task,
            out,
            _ppo(
                task,
                steps,
                num_envs,
                num_steps,
                minibatches,
                epochs,
                lr,
                lr_horizon,
                value_clip,
                adv_norm,
                obs_norm_update,
                target_kl,
            ),
            seed,
            cfg,
            resume,
            show_progress=not quiet,
            env_options=_env_options(broken_joints),
        )
    except RunError as err:
        _fail(err)
    console.print(f"run in {run.path}")


@app.command(name="eval")
def eval_(
    run: Path = typer.Argument(..., help="run directory"),
    episodes: int = typer.Option(10),
    video: Path = typer.Option(None, help="write one episode as .mp4 (needs imageio-ffmpeg) or .gif"),
    seed: int = typer.Option(12_345),
    checkpoint: str = typer.Option(
        "best_or_latest",
        help="best_or_latest (best.pt where the run kept one) or latest (what it ended with)",
    ),
    sensor_noise: float = typer.Option(
        0.0, help="raw Gaussian noise of this std on the entries that varied in training (docs/ROBUSTNESS.md)"
    ),
    obs_noise: float = typer.Option(0.0, help="raw Gaussian noise of this std on every observation entry"),
    relative_noise: float = typer.Option(0.0, help="noise of this many of each entry's own std"),
    no_joint_velocities: bool = typer.Option(False, "--no-joint-velocities", help="joint velocities read 0"),
    actuator_strength: float = typer.Option(1.0, help="every actuator at this fraction of its strength"),
    broken_joint: list[str] = typer.Option(
        None, help="a joint (partition name) without its actuator; repeat the flag for more"
    ),
):
    """Deterministic return (and the paper's return without the action penalty) of a run, as
    trained or under the robustness conditions (no further training; docs/ROBUSTNESS.md)."""
    from memo.evaluate import evaluate_run

    options = {"obs_noise_std": obs_noise} if obs_noise else {}
    if no_joint_velocities:
        options["drop_joint_velocities"] = True
    if actuator_strength != 1.0:
        options["actuator_strength"] = actuator_strength
    if broken_joint:
        options["broken_joints"] = list(broken_joint)
    try:
        r = evaluate_run(
            run, episodes, seed, video, options or None, checkpoint,
            normalized_noise_std=relative_noise, varying_noise_std=sensor_noise,
        )  # fmt: skip
    except RunError as err:
        _fail(err)
    success = f"  success {r['success_rate']:.0%}" if "success_rate" in r else ""
    typer.echo(
        f"return {r['return']:.3f} +- {r['return_std']:.3f}  eval_return {r['eval_return']:.3f}{success}  "
        f"({r['episodes']} episodes, {r['checkpoint']}, step {r['step']})"
    )
    under = _conditions(r)
    if under:
        typer.echo(f"under {under}")


def _conditions(result: dict) -> str:
    """What an evaluation ran under, besides the task as trained (empty: nothing)."""
    parts = [f"{k}={v}" for k, v in result.get("options", {}).items()]
    if "varying_noise_std" in result:
        parts.append(
            f"sensor noise {result['varying_noise_std']:g} on {result['noised_entries']} varying entries"
        )
    if "normalized_noise_std" in result:
        parts.append(f"noise of {result['normalized_noise_std']:g} of each entry's std")
    return ", ".join(parts)


@app.command()
def analyze(
    run: Path = typer.Argument(..., help="modular run (memo imitate / transfer / train --policy modular)"),
    run2: Path = typer.Argument(None, help="a second run to compare, e.g. the no-noise ablation"),
    out: Path = typer.Option(None, help="output directory (default RUN/analysis)"),
    states: int = typer.Option(2048, help="visited states (deterministic rollout of the run's policy)"),
    seed: int = typer.Option(12_345, help="seed of the rollout's envs (as memo eval)"),
):
    """Singular values of d(module actions)/d(module chunk): CSV, a histogram per module type."""
    from memo import analyze as lib

    try:
        result = lib.analyze([run] if run2 is None else [run, run2], out, states, seed)
    except RunError as err:
        _fail(err)
    typer.echo(lib.table(result))
    console.print(f"singular values in {result.csv}, histograms in {result.out}")


@app.command("export-pretrained")
def export_pretrained(
    run: Path = typer.Argument(..., help="modular run (memo imitate output, or a memo pretrain DIR)"),
    out: Path = typer.Option(..., help="where to write it, e.g. pretrained/centipede-6"),
    episodes: int = typer.Option(10, help="eval episodes for the return stated in its README (0: skip)"),
    force: bool = typer.Option(False, "--force", help="replace a non-empty --out"),
):
    """Copy what `memo transfer --from` needs (no optimiser state) into a small shippable folder."""
    from memo.pretrained import export_pretrained as lib

    try:
        path = lib(run, out, episodes, force)
    except RunError as err:
        _fail(err)
    console.print(f"pretrained modules in {path} (see {path / 'README.md'})")


@app.command()
def demo(
    from_run: Path = typer.Option(Path("pretrained/centipede-6"), "--from", help="pretrained modules"),
    to: Path = typer.Option(Path("robots/centipede-12.yaml"), help="the new robot's YAML"),
    task: str = typer.Option("locomotion-frozen"),
    steps: int = typer.Option(100_000, help="env steps for each of the two runs"),
    out: Path = typer.Option(Path("runs/demo"), help="demo directory"),
    num_envs: int = NUM_ENVS,
    num_steps: int = typer.Option(256, help="steps per env per rollout"),
    minibatches: int = typer.Option(4, help="minibatches per epoch (4: fast on 2 cores)"),
    seed: int = SEED,
    resume: bool = RESUME,
    quiet: bool = QUIET,
):
    """Transfer pretrained modules to a new robot beside RL (MLP) from scratch; plot both curves."""
    from memo import demo as lib

    try:
        ppo = _ppo(task, steps, num_envs, num_steps, minibatches, 10, 3e-4)
        result = lib.run_demo(from_run, to, out, ppo, task, seed, resume, show_progress=not quiet)
    except RunError as err:
        _fail(err)
    typer.echo(lib.table(result))
    console.print(f"curves in {result.png} and {result.csv}, table in {result.markdown}")


from memo.experiments.cli import app as experiment_app  # noqa: E402

app.add_typer(experiment_app, name="experiment")


if __name__ == "__main__":
    app()
