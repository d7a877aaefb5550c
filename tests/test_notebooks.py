"""The notebooks run end to end at the smoke scale, each in a fresh kernel and a temp folder."""

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[1]

# A two-method, one-seed experiment on the smallest robots: the full smoke spec runs ~20 jobs,
# too many for the test suite; this exercises the same run -> report path with 4.
SMOKE_SPEC = f"""name: notebook-smoke
train_robot: {ROOT / "robots/centipede-4.yaml"}
transfer_robots: [{ROOT / "robots/centipede-6.yaml"}]
task: locomotion-frozen
methods: [memo, rl-mlp]
seeds: [0]
scales:
  smoke: {{expert_steps: 1024, imitation_iterations: 2, transfer_steps: 1024, num_envs: 4, rollout_steps: 64, imitation_steps: 64, validation_episodes: 4}}
"""


def execute(name: str, workdir: Path) -> nbformat.NotebookNode:
    notebook = nbformat.read(ROOT / "notebooks" / name, as_version=4)
    # "python3" is ipykernel's own kernel: jupyter_client always offers it and starts it with
    # this interpreter, so a fresh venv needs no `ipykernel install`.
    client = NotebookClient(
        notebook, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(workdir)}}
    )
    return client.execute()


@pytest.fixture
def notebook_env(monkeypatch, tmp_path):
    """The kernel inherits this process's environment: point the notebooks at temp folders."""
    monkeypatch.setenv("MEMO_REPO", str(ROOT))
    monkeypatch.setenv("MEMO_NOTEBOOK_OUT", str(tmp_path / "out"))
    monkeypatch.setenv("MEMO_NOTEBOOK_SCALE", "smoke")
    monkeypatch.setenv("MEMO_THREADS", "1")  # the suite runs 2 workers on 2 cores
    return monkeypatch


def outputs(notebook) -> str:
    """Printed text and the plain / Markdown form of every displayed value."""
    found = []
    for cell in notebook.cells:
        for o in cell.get("outputs", []):
            data = o.get("data", {})
            found += [
                str(o.get("text", "")),
                str(data.get("text/plain", "")),
                str(data.get("text/markdown", "")),
            ]
    return "\n".join(found)


def test_committed_notebooks_have_no_outputs():
    for path in sorted((ROOT / "notebooks").glob("*.ipynb")):
        notebook = nbformat.read(path, as_version=4)
        assert all(not c.get("outputs") for c in notebook.cells if c.cell_type == "code"), path.name


def test_design_a_robot(notebook_env, tmp_path):
    text = outputs(execute("01_design_a_robot.ipynb", tmp_path))
    assert "my-centipede-8" in text and "transferable: ('leg', 'segment')" in text
    assert (tmp_path / "out/01_design/build/my-centipede-8/robot.png").is_file()


def test_transfer_from_pretrained(notebook_env, tmp_path, tiny_pretrained):
    notebook_env.setenv("MEMO_PRETRAINED", str(tiny_pretrained))
    text = outputs(execute("02_transfer_from_pretrained.ipynb", tmp_path))
    assert "steps to reach" in text and "['leg', 'segment']" in text
    assert (tmp_path / "out/02_transfer-smoke/curves.png").is_file()


def test_experiment_report(notebook_env, tmp_path):
    spec = tmp_path / "notebook-smoke.yaml"
    spec.write_text(SMOKE_SPEC)
    notebook_env.setenv("MEMO_EXPERIMENT_SPEC", str(spec))
    text = outputs(execute("03_experiment_report.ipynb", tmp_path))
    assert "sample-efficiency ratio" in text
    assert (tmp_path / "out/03_experiment/notebook-smoke/smoke/report/centipede-6.png").is_file()
