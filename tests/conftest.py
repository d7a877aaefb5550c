"""Fixtures shared across test folders."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def tiny_pretrained(tmp_path_factory) -> Path:
    """A real (tiny-budget) `memo pretrain` of centipede-4, exported like the shipped runs.

    centipede-4 has the same module types (leg, segment) as centipede-6 and is faster to train;
    the folder is named centipede-6 because that is what the demo and notebooks look for."""
    from typer.testing import CliRunner

    from memo.cli import app

    d = tmp_path_factory.mktemp("pretrained")
    tiny = ["--steps", "2048", "--num-envs", "4", "--num-steps", "64", "--iterations", "2"]
    tiny += ["--steps-per-iter", "64", "--val-episodes", "4", "--quiet"]
    r = CliRunner().invoke(
        app, ["pretrain", str(ROOT / "robots/centipede-4.yaml"), "--out", str(d / "run"), *tiny]
    )
    assert r.exit_code == 0, r.output
    out = d / "pretrained" / "centipede-6"
    r = CliRunner().invoke(app, ["export-pretrained", str(d / "run"), "--out", str(out), "--episodes", "2"])
    assert r.exit_code == 0, r.output
    return out
