"""Tiny-budget end-to-end runs of every CLI command, and the bad-input paths."""

import sys

import pytest
from typer.testing import CliRunner

from memo.cli import app

R = "robots/centipede-4.yaml"
TINY = ["--num-envs", "2", "--num-steps", "64", "--minibatches", "2", "--epochs", "1", "--quiet"]


def run(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("runs")
    r = run("train", R, "--steps", 256, "--out", d / "expert", *TINY)
    assert r.exit_code == 0, r.output
    r = run(
        "imitate",
        "--expert",
        d / "expert",
        "--out",
        d / "memo",
        "--iterations",
        2,
        "--steps-per-iter",
        32,
        "--num-envs",
        2,
        "--val-episodes",
        2,
        "--quiet",
    )
    assert r.exit_code == 0, r.output
    return d


def test_train_imitate_transfer_eval_resume(runs):
    d = runs
    assert (d / "expert/checkpoints/latest.pt").is_file() and (d / "expert/robot/partition.json").is_file()
    assert (d / "memo/checkpoints/best.pt").is_file()
    r = run(
        "transfer",
        "--from",
        d / "memo",
        "--to",
        "robots/centipede-6.yaml",
        "--steps",
        128,
        "--out",
        d / "t",
        *TINY,
    )
    assert r.exit_code == 0, r.output
    r = run("eval", d / "t", "--episodes", 2)
    assert r.exit_code == 0 and "return" in r.output, r.output
    lines = (d / "expert/metrics.csv").read_text().splitlines()
    r = run("train", R, "--steps", 512, "--out", d / "expert", "--resume", *TINY)
    assert r.exit_code == 0, r.output
    after = (d / "expert/metrics.csv").read_text().splitlines()
    assert len(after) == len(lines) + 2 and after[: len(lines)] == lines


def test_transfer_with_a_target_kl_logs_its_adam_steps(runs):
    """A limit no minibatch's KL stays under: each update takes its first minibatch's step only."""
    out = runs / "t-kl"
    to = ["--to", "robots/centipede-6.yaml", "--steps", 256, "--out", out]
    r = run("transfer", "--from", runs / "memo", *to, *TINY, "--epochs", 2, "--target-kl", 1e-9)
    assert r.exit_code == 0, r.output
    header, *rows = (out / "metrics.csv").read_text().splitlines()
    steps = header.split(",").index("adam_steps")
    assert len(rows) == 2 and all(row.split(",")[steps] == "1" for row in rows)


def test_pretrain(tmp_path):
    r = run(
        "pretrain",
        R,
        "--out",
        tmp_path / "p",
        "--steps",
        128,
        "--num-envs",
        2,
        "--num-steps",
        64,
        "--minibatches",
        2,
        "--iterations",
        1,
        "--steps-per-iter",
        16,
        "--val-episodes",
        2,
        "--quiet",
    )
    assert r.exit_code == 0, r.output
    assert (tmp_path / "p/expert/config.yaml").is_file() and (
        tmp_path / "p/memo/checkpoints/best.pt"
    ).is_file()


def test_bad_inputs_fail_cleanly_and_touch_nothing(runs, tmp_path):
    d = runs
    snapshot = {p: p.read_bytes() for p in (d / "expert").rglob("*") if p.is_file()}
    cases = [
        (["train", R, "--out", d / "expert", *TINY], "already holds a run"),
        (["train", "robots/worm-6.yaml", "--out", d / "expert", "--resume", *TINY], "centipede run"),
        (["train", "robots/centipede-6.yaml", "--out", d / "expert", "--resume", *TINY], "partition"),
        (["train", R, "--task", "swim", "--out", tmp_path / "x", *TINY], "unknown task"),
        (
            [
                "transfer",
                "--from",
                d / "expert",
                "--to",
                "robots/centipede-6.yaml",
                "--out",
                tmp_path / "y",
                *TINY,
            ],
            "a new robot needs modules",
        ),
        (["eval", tmp_path / "nothing"], "not a memo run"),
        (["train", R, "--target-kl", "0", "--out", tmp_path / "z", *TINY], "--target-kl must be a positive"),
    ]
    for args, message in cases:
        r = run(*args)
        assert r.exit_code != 0 and message in r.output, (args, r.output)
    assert {p: p.read_bytes() for p in (d / "expert").rglob("*") if p.is_file()} == snapshot


def test_eval_video_it_cannot_write_fails_naming_the_fix_and_writes_nothing(runs, tmp_path, monkeypatch):
    """No mp4 writer (imageio-ffmpeg missing): an error, not a gif in the mp4's place."""
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # `import imageio_ffmpeg` fails
    cases = [
        ("ep.mp4", "install it (pip install imageio-ffmpeg) or ask for a .gif path"),
        ("ep.webm", "a video is written as .mp4 or .gif"),
    ]
    for name, message in cases:
        r = run("eval", runs / "memo", "--episodes", 1, "--video", tmp_path / name)
        assert r.exit_code == 1 and message in r.output and "Traceback" not in r.output, r.output
    assert list(tmp_path.iterdir()) == []


def test_corrupt_checkpoint(runs, tmp_path):
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(runs / "memo", copy)
    (copy / "checkpoints/best.pt").write_bytes(b"not a checkpoint")
    r = run("eval", copy)
    assert r.exit_code != 0 and "corrupt" in r.output, r.output
    (copy / "checkpoints/best.pt").unlink()
    (copy / "checkpoints/latest.pt").unlink()
    r = run("transfer", "--from", copy, "--to", R, "--out", tmp_path / "z", *TINY)
    assert r.exit_code != 0 and "no checkpoint" in r.output, r.output


def test_missing_type_cli_error(tmp_path):
    r = run(
        "train", "robots/worm-6.yaml", "--policy", "modular", "--steps", 128, "--out", tmp_path / "w", *TINY
    )
    assert r.exit_code == 0, r.output
    r = run("transfer", "--from", tmp_path / "w", "--to", R, "--out", tmp_path / "t", *TINY)
    assert r.exit_code != 0 and "--train-missing" in r.output, r.output
    r = run(
        "transfer",
        "--from",
        tmp_path / "w",
        "--to",
        R,
        "--out",
        tmp_path / "t",
        "--train-missing",
        "--steps",
        128,
        *TINY,
    )
    assert r.exit_code == 0, r.output


def test_a_command_that_fails_on_its_input_leaves_nothing_behind(runs, tmp_path):
    """Every argument and input is checked before the run folder is made."""
    d, out = runs, tmp_path / "new"
    steps = ["--steps", 256]
    cases = [
        (["train", R, "--out", out, "--steps", -5, *TINY], "--steps"),
        (["train", R, "--out", out, *steps, *TINY[:-1], "--num-envs", 0], "--num-envs"),
        (
            [
                "train",
                R,
                "--out",
                out,
                "--steps",
                256,
                "--num-envs",
                2,
                "--num-steps",
                64,
                "--minibatches",
                3,
            ],
            "divide",
        ),
        (
            ["train", R, "--out", out, "--steps", 64, *TINY],
            "--steps (64) is less than one rollout (--num-envs x --num-steps",
        ),
        (
            ["transfer", "--from", tmp_path / "nowhere", "--to", R, "--out", out, "--steps", 10, *TINY],
            "--from",
        ),
        (["train", R, "--out", out, *steps, "--seed", -1, *TINY], "--seed"),
        (["train", R, "--task", "swim", "--out", out, *steps, *TINY], "unknown task"),
        (["train", R, "--task", "grasp-cube", "--out", out, *steps, *TINY], "claw"),
        (
            [
                "transfer",
                "--from",
                d / "expert",
                "--to",
                "robots/centipede-6.yaml",
                "--out",
                out,
                *steps,
                *TINY,
            ],
            "a new robot",
        ),
        (
            [
                "transfer",
                "--from",
                d / "memo",
                "--to",
                "robots/claw-4.yaml",
                "--task",
                "grasp-cube",
                "--out",
                out,
                *steps,
                *TINY,
            ],
            "--train-missing",
        ),
        (["imitate", "--expert", d / "expert", "--out", out, "--iterations", 0], "--iterations"),
    ]
    for args, message in cases:
        r = run(*args)
        assert r.exit_code != 0 and message in r.output, (args, r.output)
        assert not out.exists(), (args, "left", sorted(out.rglob("*")))


def test_an_out_folder_holding_something_else_is_refused(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    r = run("train", R, "--out", out, "--steps", 256, *TINY)
    assert r.exit_code != 0 and "not a memo run" in r.output, r.output
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]


def test_resume_refuses_a_checkpoint_of_an_earlier_format(runs, tmp_path):
    import shutil

    import torch

    copy = tmp_path / "old"
    shutil.copytree(runs / "expert", copy)
    ckpt = torch.load(copy / "checkpoints/latest.pt", weights_only=False)
    del ckpt["format"]  # what memo wrote before checkpoints had a format
    torch.save(ckpt, copy / "checkpoints/latest.pt")
    r = run("train", R, "--out", copy, "--steps", 512, "--resume", *TINY)
    assert r.exit_code != 0 and "earlier memo" in r.output, r.output
    assert run("eval", copy, "--episodes", 1).exit_code == 0  # still evaluated
    ckpt["format"] = 99
    torch.save(ckpt, copy / "checkpoints/latest.pt")
    r = run("eval", copy, "--episodes", 1)
    assert r.exit_code != 0 and "format-99" in r.output and "upgrade memo" in r.output, r.output
