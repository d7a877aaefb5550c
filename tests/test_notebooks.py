"""The notebooks run end to end at the smoke scale, each in a fresh kernel and a temp folder; the
committed ones carry the outputs of notebooks/execute.py."""

import importlib.util
import tempfile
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
    for cell in notebook.cells:  # the committed outputs: the assertions must read fresh ones
        if cell.cell_type == "code":
            cell.outputs, cell.execution_count = [], None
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


def committed(name: str) -> nbformat.NotebookNode:
    return nbformat.read(ROOT / "notebooks" / name, as_version=4)


def executor():
    spec = importlib.util.spec_from_file_location("notebooks_execute", ROOT / "notebooks" / "execute.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def shown(cell) -> list:
    """A cell's outputs but stderr (warnings and logs may come and go between runs)."""
    return [o for o in cell.get("outputs", []) if o.get("name") != "stderr"]


def images(cell) -> bool:
    return any("image/png" in o.get("data", {}) for o in cell.get("outputs", []))


def test_committed_notebooks_carry_outputs():
    """Executed by notebooks/execute.py from the code as committed, figures in, no temp paths."""
    sources_hash = executor().sources_hash
    paths = sorted((ROOT / "notebooks").glob("*.ipynb"))
    assert len(paths) == 3
    for path in paths:
        notebook = nbformat.read(path, as_version=4)
        memo = notebook.metadata.get("memo", {})
        assert memo.get("executed_by") == "notebooks/execute.py", f"{path.name}: run notebooks/execute.py"
        assert memo.get("sources") == sources_hash(notebook), f"{path.name}: code changed since execute.py"
        code = [c for c in notebook.cells if c.cell_type == "code"]
        assert [c.execution_count for c in code] == list(range(1, len(code) + 1)), path.name
        for cell in code:
            assert "execution" not in cell.metadata, path.name  # timings are stripped
            if "Image(" in cell.source or "plt.imshow" in cell.source:
                assert images(cell), f"{path.name}: no figure in {cell.source!r}"
        text = outputs(notebook)
        for temp in {tempfile.gettempdir().rstrip("/") + "/", "/tmp/"}:
            assert temp not in text, f"{path.name}: a temp path in its outputs"
        assert not [o for c in code for o in c.outputs if o.output_type == "error"], path.name


def assert_committed_like(name: str, fresh) -> None:
    """Every code cell that gives output fresh has output committed, a figure where it shows one."""
    shipped = [c for c in committed(name).cells if c.cell_type == "code"]
    run = [c for c in fresh.cells if c.cell_type == "code"]
    assert [c.source for c in shipped] == [c.source for c in run]
    for a, b in zip(shipped, run, strict=True):
        if shown(b):
            assert shown(a), f"{name}: no committed output for {a.source!r}"
        assert images(a) == images(b), f"{name}: figure committed/fresh differ for {a.source!r}"


def test_design_a_robot(notebook_env, tmp_path):
    fresh = execute("01_design_a_robot.ipynb", tmp_path)
    assert_committed_like("01_design_a_robot.ipynb", fresh)
    text = outputs(fresh)
    assert "my-centipede-8" in text and "transferable: ('leg', 'segment')" in text
    assert (tmp_path / "out/01_design/build/my-centipede-8/robot.png").is_file()


def test_transfer_from_pretrained(notebook_env, tmp_path, tiny_pretrained):
    notebook_env.setenv("MEMO_PRETRAINED", str(tiny_pretrained))
    fresh = execute("02_transfer_from_pretrained.ipynb", tmp_path)
    assert_committed_like("02_transfer_from_pretrained.ipynb", fresh)
    text = outputs(fresh)
    assert "steps to reach" in text and "['leg', 'segment']" in text
    assert (tmp_path / "out/02_transfer-smoke/curves.png").is_file()


def test_experiment_report(notebook_env, tmp_path):
    spec = tmp_path / "notebook-smoke.yaml"
    spec.write_text(SMOKE_SPEC)
    notebook_env.setenv("MEMO_EXPERIMENT_SPEC", str(spec))
    fresh = execute("03_experiment_report.ipynb", tmp_path)
    assert_committed_like("03_experiment_report.ipynb", fresh)
    text = outputs(fresh)
    assert "sample-efficiency ratio" in text
    assert (tmp_path / "out/03_experiment/notebook-smoke/smoke/report/centipede-6.png").is_file()
