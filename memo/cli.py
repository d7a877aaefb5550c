"""The `memo` command line: parses arguments and calls the library, nothing more."""

from __future__ import annotations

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


def _ppo(steps, num_envs, num_steps, minibatches, epochs, lr):
    from memo.ppo import PPOConfig

    return PPOConfig(
        total_steps=steps,
        num_envs=num_envs,
        num_steps=num_steps,
        minibatches=minibatches,
        epochs=epochs,
        lr=lr,
    )


def _net(hidden: str, master_dim: int):
    from memo.train import NetConfig

    return NetConfig(hidden=tuple(int(h) for h in hidden.split(",")), master_dim=master_dim)


STEPS = typer.Option(1_000_000, help="total env steps")
NUM_ENVS = typer.Option(8, help="parallel envs")
NUM_STEPS = typer.Option(2048, help="steps per env per rollout")
MINIBATCHES = typer.Option(32, help="minibatches per epoch")
EPOCHS = typer.Option(10, help="PPO epochs per rollout")
LR = typer.Option(3e-4, help="Adam learning rate (linearly decayed)")
SEED = typer.Option(0, help="seed of envs, sampling and initialisation")
RESUME = typer.Option(False, "--resume", help="continue the run in --out where it stopped")
QUIET = typer.Option(False, "--quiet", help="no progress bar")


@app.command()
def train(
    robot: Path = typer.Argument(..., help="robot YAML"),
    task: str = typer.Option("locomotion-frozen"),
    policy: str = typer.Option("mlp", help="mlp | modular"),
    steps: int = STEPS,
    out: Path = typer.Option(..., help="run directory"),
    num_envs: int = NUM_ENVS,
    num_steps: int = NUM_STEPS,
    minibatches: int = MINIBATCHES,
    epochs: int = EPOCHS,
    lr: float = LR,
    hidden: str = typer.Option("64,64", help="MLP policy/critic layers"),
    master_dim: int = typer.Option(128, help="modular: master width D"),
    seed: int = SEED,
    resume: bool = RESUME,
    quiet: bool = QUIET,
):
    """PPO from scratch: the expert (mlp) or the RL (Modular) baseline (modular)."""
    import torch

    from memo import train as lib

    try:
        torch.manual_seed(seed)  # network initialisation
        run = lib.train(
            robot,
            task,
            policy,
            out,
            _ppo(steps, num_envs, num_steps, minibatches, epochs, lr),
            seed,
            _net(hidden, master_dim),
            resume,
            show_progress=not quiet,
        )
    except RunError as err:
        _fail(err)
    console.print(f"run in {run.path}")


def _imitation_cfg(
    iterations, steps_per_iter, num_envs, lr, batch_size, noise_std, ablation, val_episodes, master_dim
):
    from memo.imitation import ImitationConfig
    from memo.train import NetConfig

    if ablation not in ("none", "no-noise", "l1", "l2"):
        raise RunError(f"unknown ablation {ablation!r}; expected none | no-noise | l1 | l2")
    return ImitationConfig(
        iterations=iterations,
        steps_per_iter=steps_per_iter,
        num_envs=num_envs,
        lr=lr,
        batch_size=batch_size,
        noise_std=0.0 if ablation != "none" else noise_std,
        penalty=ablation if ablation in ("l1", "l2") else "none",
        val_episodes=val_episodes,
        net=NetConfig(master_dim=master_dim),
    )


ITER = typer.Option(175, help="DAgger iterations")
SPI = typer.Option(256, help="steps per env per DAgger iteration")
IL_LR = typer.Option(2e-3, help="Adam lr (paper: 2e-3 locomotion, 7e-3 claw)")
IL_BATCH = typer.Option(1024, help="batch size (paper: 1024 locomotion, 512 claw)")
NOISE = typer.Option(1.0, help="std of the noise on the master output")
ABLATION = typer.Option("none", help="none | no-noise | l1 | l2 (penalty on the master signal, no noise)")
VAL = typer.Option(50, help="held-out expert episodes for model selection")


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
    val_episodes: int = VAL,
    master_dim: int = typer.Option(128, help="master width D"),
    seed: int = SEED,
    resume: bool = RESUME,
    quiet: bool = QUIET,
):
    """DAgger with noise injection: the expert distilled into a modular policy."""
    import torch

    from memo import imitation as lib

    try:
        torch.manual_seed(seed)
        cfg = _imitation_cfg(
            iterations,
            steps_per_iter,
            num_envs,
            lr,
            batch_size,
            noise_std,
            ablation,
            val_episodes,
            master_dim,
        )
        run = lib.imitate(expert, out, cfg, seed, resume, show_progress=not quiet)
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
    seed: int = SEED,
    resume: bool = RESUME,
    quiet: bool = QUIET,
):
    """Train the expert into OUT/expert, then imitate it into OUT/memo (transfer from OUT/memo)."""
    import torch

    from memo import imitation
    from memo import train as lib

    try:
        torch.manual_seed(seed)
        expert_dir, memo_dir = out / "expert", out / "memo"
        expert_done = resume and (expert_dir / "checkpoints" / "latest.pt").is_file()
        lib.train(
            robot,
            task,
            "mlp",
            expert_dir,
            _ppo(steps, num_envs, num_steps, minibatches, 10, 3e-4),
            seed,
            None,
            expert_done,
            show_progress=not quiet,
        )
        cfg = _imitation_cfg(
            iterations, steps_per_iter, num_envs, 2e-3, 1024, noise_std, ablation, val_episodes, 128
        )
        memo_done = resume and (memo_dir / "checkpoints" / "latest.pt").is_file()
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
    fine_tune: bool = typer.Option(False, "--fine-tune", help="train the loaded modules too"),
    train_missing: bool = typer.Option(False, "--train-missing", help="train types the pretrained run lacks"),
    log_std: float = typer.Option(-1.0, help="fixed action log-std"),
    seed: int = SEED,
    resume: bool = RESUME,
    quiet: bool = QUIET,
):
    """Load the pretrained modules into the new robot's policy, freeze them, train a new master."""
    import torch

    from memo import transfer as lib

    try:
        torch.manual_seed(seed)
        run = lib.transfer(
            from_run,
            to,
            task,
            out,
            _ppo(steps, num_envs, num_steps, minibatches, epochs, lr),
            seed,
            fine_tune,
            train_missing,
            log_std,
            resume,
            show_progress=not quiet,
        )
    except RunError as err:
        _fail(err)
    console.print(f"run in {run.path}")


@app.command(name="eval")
def eval_(
    run: Path = typer.Argument(..., help="run directory"),
    episodes: int = typer.Option(10),
    video: Path = typer.Option(None, help="write one episode as an mp4"),
    seed: int = typer.Option(12_345),
):
    """Deterministic return (and the paper's return without the action penalty) of a run."""
    from memo.evaluate import evaluate_run

    try:
        r = evaluate_run(run, episodes, seed, video)
    except RunError as err:
        _fail(err)
    typer.echo(
        f"return {r['return']:.3f} +- {r['return_std']:.3f}  eval_return {r['eval_return']:.3f}  "
        f"({r['episodes']} episodes, step {r['step']})"
    )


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
        ppo = _ppo(steps, num_envs, num_steps, minibatches, 10, 3e-4)
        result = lib.run_demo(from_run, to, out, ppo, task, seed, resume, show_progress=not quiet)
    except RunError as err:
        _fail(err)
    typer.echo(lib.table(result))
    console.print(f"curves in {result.png} and {result.csv}, table in {result.markdown}")


from memo.experiments.cli import app as experiment_app  # noqa: E402

app.add_typer(experiment_app, name="experiment")


if __name__ == "__main__":
    app()
