"""Execute the shipped notebooks and save them in place with their outputs and figures.

    python notebooks/execute.py                           # all of notebooks/*.ipynb
    python notebooks/execute.py 02_transfer_from_pretrained.ipynb [--scale smoke]

Each notebook runs in a fresh "python3" kernel (nbclient) on the repository's real inputs
(robots/, pretrained/centipede-6), with its outputs written under a temporary folder that is
deleted afterwards. Notebook 03's default spec (5 methods x 3 seeds) is too long for this, so it
runs experiments/centipede-6-to-12.yaml cut to two methods and two seeds (EXPERIMENT_CUT below),
from a temp file.

The saved notebooks do not depend on the machine: in every text output the temporary output
folder becomes `<out>`, the rest of the temp folder `<tmp>`, the repository `<repo>` and the
interpreter's prefix `<venv>`. stderr (library logs) and volatile metadata (execution timings,
kernel versions) are dropped;
`metadata.memo` records the scale and a hash of the code cells, so tests/test_notebooks.py can
tell that the committed outputs come from the committed code.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import sys
import tempfile
import time
from pathlib import Path

import nbformat
import yaml
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"

# Notebook 03's spec: the shipped centipede-6 -> centipede-12 experiment (its robots, task and
# budgets per scale) cut to MeMo and RL (MLP), two seeds (so the report has a std).
EXPERIMENT = ROOT / "experiments" / "centipede-6-to-12.yaml"
EXPERIMENT_CUT = {"name": "centipede-6-to-12-notebook", "methods": ["memo", "rl-mlp"], "seeds": [0, 1]}


def experiment_spec() -> str:
    """The cut spec as YAML, its robot paths absolute (the file is written to a temp folder)."""
    spec = yaml.safe_load(EXPERIMENT.read_text())
    spec["train_robot"] = str((EXPERIMENT.parent / spec["train_robot"]).resolve())
    spec["transfer_robots"] = [str((EXPERIMENT.parent / r).resolve()) for r in spec["transfer_robots"]]
    return yaml.safe_dump({**spec, **EXPERIMENT_CUT}, sort_keys=False)


TEXT_KEYS = ("text/plain", "text/markdown", "text/html", "text/latex")


def sources_hash(notebook) -> str:
    """What the outputs were made from: every code cell's source, in order."""
    code = [c.source for c in notebook.cells if c.cell_type == "code"]
    return hashlib.sha256("\n\0\n".join(code).encode()).hexdigest()[:16]


def placeholders(tmp: Path) -> list[tuple[str, str]]:
    """Machine paths -> stable names, longest first (the output folder sits inside the temp one)."""
    pairs = {
        str(tmp / "out"): "<out>",
        str(tmp.resolve() / "out"): "<out>",
        str(tmp): "<tmp>",
        str(tmp.resolve()): "<tmp>",
        str(ROOT): "<repo>",
        sys.prefix: "<venv>",
    }
    return sorted(pairs.items(), key=lambda kv: -len(kv[0]))


def scrub(text: str, pairs: list[tuple[str, str]]) -> str:
    for path, name in pairs:
        text = text.replace(path, name)
    return text


def clean(notebook, pairs: list[tuple[str, str]], scale: str) -> None:
    """Paths to placeholders in every text output; drop stderr, timings and the kernel's versions.

    stderr is the libraries' logs and warnings (Ray's timestamped start-up lines, tqdm's missing
    ipywidgets): they differ per machine and run and say nothing about the notebook."""
    for cell in notebook.cells:
        cell.metadata.pop("execution", None)
        if cell.cell_type != "code":
            continue
        cell.outputs = [o for o in cell.outputs if o.get("name") != "stderr"]
        for output in cell.outputs:
            if "text" in output:
                output.text = scrub(output.text, pairs)
            for key in TEXT_KEYS:
                if key in output.get("data", {}):
                    value = output.data[key]
                    if isinstance(value, list):
                        value = "".join(value)
                    output.data[key] = scrub(value, pairs)
            if "traceback" in output:
                output.traceback = [scrub(line, pairs) for line in output.traceback]
    notebook.metadata["language_info"] = {"name": "python"}
    notebook.metadata.pop("widgets", None)
    notebook.metadata["memo"] = {
        "executed_by": "notebooks/execute.py",
        "scale": scale,
        "sources": sources_hash(notebook),
    }


def execute(path: Path, scale: str, timeout: int) -> float:
    notebook = nbformat.read(path, as_version=4)
    for cell in notebook.cells:
        if cell.cell_type == "code":
            cell.outputs, cell.execution_count = [], None
    with tempfile.TemporaryDirectory(prefix="memo-notebook-") as tmp:
        tmp = Path(tmp)
        spec = tmp / "experiment.yaml"
        spec.write_text(experiment_spec())
        env = {
            "MEMO_REPO": str(ROOT),
            "MEMO_NOTEBOOK_OUT": str(tmp / "out"),
            "MEMO_NOTEBOOK_SCALE": scale,
            "MEMO_PRETRAINED": str(ROOT / "pretrained" / "centipede-6"),
            "MEMO_EXPERIMENT_SPEC": str(spec),
            "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),  # notebook 01 renders offscreen
        }
        saved = {k: os.environ.get(k) for k in env}
        os.environ.update(env)  # the kernel inherits this process's environment
        start = time.perf_counter()
        try:
            # "python3" is ipykernel's own kernel, started with this interpreter.
            NotebookClient(
                notebook, timeout=timeout, kernel_name="python3", resources={"metadata": {"path": str(tmp)}}
            ).execute()
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
        seconds = time.perf_counter() - start
        clean(notebook, placeholders(tmp), scale)
    nbformat.write(notebook, path)
    return seconds


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("names", nargs="*", help="notebooks in notebooks/ (default: all)")
    parser.add_argument("--scale", default="smoke", help="MEMO_NOTEBOOK_SCALE (default: smoke)")
    parser.add_argument("--timeout", type=int, default=1200, help="seconds per cell (default: 1200)")
    args = parser.parse_args(argv)
    paths = [NOTEBOOKS / Path(n).name for n in args.names] or sorted(NOTEBOOKS.glob("*.ipynb"))
    total = 0.0
    for path in paths:
        if not path.is_file():
            parser.error(f"no notebook {path}")
        seconds = execute(path, args.scale, args.timeout)
        total += seconds
        print(f"{path.relative_to(ROOT)}: {seconds:.0f} s, {path.stat().st_size / 1024:.0f} KiB", flush=True)
    print(f"{len(paths)} notebook(s) in {total:.0f} s")


if __name__ == "__main__":
    main()
