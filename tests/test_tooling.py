"""The test command also lints: ruff (a dev dependency) must pass on all project code."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_clean():
    result = subprocess.run(
        [sys.executable, "-m", "ruff", "check", "morphogen", "memo", "tests", "benchmarks"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stdout + result.stderr


def test_morphogen_does_not_import_torch_or_memo():
    code = "import sys, morphogen, morphogen.envs; assert 'torch' not in sys.modules and 'memo' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)
