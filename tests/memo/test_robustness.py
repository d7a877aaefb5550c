"""`memo experiment robustness` on a tiny real experiment (centipede-4 -> centipede-6, memo and
rl-mlp, one seed, a few PPO updates): every condition for every method, the same broken joints
for all, the cache, a condition that changes the return, bad options, unfinished jobs."""

import csv
import importlib.util
import json
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from memo.cli import app
from memo.envs import load_robot, make_env
from memo.errors import RunError
from memo.evaluate import evaluate_run, varying_entries
from memo.experiments import load_experiment
from memo.experiments import robustness as rb
from memo.experiments.plan import plan
from memo.experiments.runner import DONE_MARKER, JobResult, code_commit
from memo.runs import load_run_checkpoint, load_run_robot

ROOT = Path(__file__).resolve().parents[2]
SPEC = """\
name: tiny-robust
train_robot: {robots}/centipede-4.yaml
transfer_robots: [{robots}/centipede-6.yaml]
task: locomotion-frozen
methods: [memo, rl-mlp]
seeds: {seeds}
scales:
  smoke: {{expert_steps: 512, imitation_iterations: 2, transfer_steps: 512, num_envs: 4, rollout_steps: 64,
          minibatches: 2, imitation_steps: 32, validation_episodes: 2}}
"""
EPISODES = 4
CONDITIONS = (
    "clean", "sensor noise 0.05", "obs noise 0.25 std", "no joint velocities", "actuators 50%", "broken joints 10%"
)  # fmt: skip


def _cli(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def _spec(work: Path, seeds) -> Path:
    path = work / f"tiny-{len(seeds)}.yaml"
    path.write_text(SPEC.format(robots=ROOT / "robots", seeds=list(seeds)))
    return path


@pytest.fixture(scope="module")
def experiment(tmp_path_factory):
    """Every job of the one-seed experiment run in-process (the `memo` command each names, then
    its done marker, as the runner writes it): cheaper than a subprocess per job."""
    work = tmp_path_factory.mktemp("robust")
    spec_path, root = _spec(work, [0]), work / "root"
    spec = load_experiment(spec_path)
    for job in plan(spec, "smoke", root):
        r = _cli(*job.args, "--quiet")
        assert r.exit_code == 0, r.output
        result = JobResult(job.name, True, False, 0.0, 0.0, "", commit=code_commit())
        (root / job.name / DONE_MARKER).write_text(json.dumps(result.__dict__))
    return work, spec_path, spec, root


@pytest.fixture(scope="module")
def first(experiment):
    """The first robustness invocation: (markdown, progress events)."""
    _, _, spec, root = experiment
    events = []
    path, skipped = rb.write_robustness(
        spec, "smoke", root, "test-command", EPISODES, progress=lambda p, i, n: events.append(p)
    )
    assert skipped == []
    return path.read_text(), events


def _transfer_dirs(root: Path) -> dict[str, Path]:
    return {m: root / "transfer" / "centipede-6" / m / "seed0" for m in ("memo", "rl-mlp")}


def _rows(root: Path) -> list[dict]:
    with open(root / rb.CSV_NAME, newline="") as f:
        return list(csv.DictReader(f))


def test_every_condition_for_every_method(experiment, first):
    _, _, _, root = experiment
    text, events = first
    assert text.startswith("# Robustness: tiny-robust (smoke scale)") and "Made by `test-command`." in text
    assert "Runs made at commit(s):" in text and "checkpoints/latest.pt" in text
    header = next(line for line in text.splitlines() if line.startswith("| method |"))
    assert header.split(" | ")[3:] == [*CONDITIONS[:-1], CONDITIONS[-1] + " |"]
    for method in ("memo", "rl-mlp"):
        row = next(line for line in text.splitlines() if line.startswith(f"| {method} |"))
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert cells[1] == "1/1" and cells[2] == "512"  # seeds evaluated, checkpoint step
        assert len(cells) == 3 + len(CONDITIONS) and all(" +- " in c for c in cells[3:]), row
        assert all(c.endswith("%)") for c in cells[4:])  # a share of the clean return
    rows = _rows(root)
    assert {(r["method"], r["condition"]) for r in rows} == {
        (m, c) for m in ("memo", "rl-mlp") for c in CONDITIONS
    }
    assert {r["checkpoint"] for r in rows} == {"latest.pt"} and {r["episodes"] for r in rows} == {"4"}
    assert [e.evaluated for e in events] == [len(CONDITIONS)] * 2


def test_broken_joints_are_the_same_real_joints_for_every_method(experiment, first):
    _, _, _, root = experiment
    text, _ = first
    joints = load_robot(ROOT / "robots/centipede-6.yaml").partition.joints
    broken = set()
    for run in _transfer_dirs(root).values():
        cache = json.loads((run / rb.ROBUSTNESS_CACHE).read_text())["results"]
        (entry,) = [r for r in cache.values() if r["condition"] == "broken joints 10%"]
        broken.add(tuple(entry["options"]["broken_joints"]))
    assert len(broken) == 1  # one set for both methods
    (names,) = broken
    assert len(names) == max(1, round(0.1 * len(joints))) == 2 and set(names) <= set(joints)
    assert names == rb.broken_joints(joints, 12_345)
    assert f"Broken joints (2 of {len(joints)} actuated joints" in text
    assert all(f"`{j}`" in text for j in names)


def test_a_second_invocation_evaluates_nothing(experiment, first):
    _, _, spec, root = experiment
    caches = [run / rb.ROBUSTNESS_CACHE for run in _transfer_dirs(root).values()]
    before = [p.stat().st_mtime_ns for p in caches]
    events = []
    path, _ = rb.write_robustness(
        spec, "smoke", root, "test-command", EPISODES, progress=lambda p, i, n: events.append(p)
    )
    assert [(e.evaluated, e.cached) for e in events] == [(0, len(CONDITIONS))] * 2
    assert [p.stat().st_mtime_ns for p in caches] == before
    assert path.read_text() == first[0]  # same numbers, same table


def test_the_table_names_the_commit_that_evaluated_each_cached_result(experiment, first, tmp_path):
    """A result read from the cache is what the code of its own commit measured: the table says
    which commits, not the commit of the invocation that merely read them."""
    _, _, spec, root = experiment
    commit = code_commit()
    n = 2 * len(CONDITIONS)
    if commit is None:
        assert "Evaluation commit not recorded" in first[0]
    else:
        assert f"Evaluated at commit `{commit}` ({n} results)." in first[0]
    cache_path = _transfer_dirs(root)["memo"] / rb.ROBUSTNESS_CACHE
    kept = cache_path.read_text()
    data = json.loads(kept)
    for i, result in enumerate(data["results"].values()):  # as an earlier commit cached them
        result.pop("evaluated_at", None)
        if i == 0:
            result["evaluated_at"] = "0" * 40
    cache_path.write_text(json.dumps(data))
    try:
        path, _ = rb.write_robustness(spec, "smoke", root, "test-command", EPISODES, out=tmp_path)
        text = path.read_text()
    finally:
        cache_path.write_text(kept)
    line = next(line for line in text.splitlines() if line.startswith("Evaluated at commits "))
    assert (
        f"`{'0' * 40}` (1 result)" in line
        and f"a commit not recorded ({len(CONDITIONS) - 1} results)" in line
    )
    if commit is not None:
        assert f"`{commit}` ({len(CONDITIONS)} results)" in line  # rl-mlp's, evaluated by this code


def test_conditions_change_the_return_of_a_trained_policy(experiment, first):
    _, _, _, root = experiment
    by = {(r["method"], r["condition"]): float(r["eval_return"]) for r in _rows(root)}
    for method, run in _transfer_dirs(root).items():
        assert by[method, "broken joints 10%"] != by[method, "clean"]
        clean = evaluate_run(run, EPISODES, options={}, checkpoint="latest")
        assert clean["eval_return"] == pytest.approx(by[method, "clean"], abs=1e-4)  # the CSV's clean
        limp = evaluate_run(run, EPISODES, options={"actuator_strength": 0.0}, checkpoint="latest")
        assert limp["eval_return"] != pytest.approx(clean["eval_return"], rel=1e-3)
        assert limp["options"] == {"actuator_strength": 0.0} and "options" not in clean
        # relative noise (after the normaliser): seeded, so the same twice, and not the clean return
        noisy = [
            evaluate_run(run, EPISODES, checkpoint="latest", normalized_noise_std=0.25) for _ in range(2)
        ]
        assert noisy[0]["eval_return"] == noisy[1]["eval_return"] != clean["eval_return"]
        assert noisy[0]["eval_return"] == pytest.approx(by[method, "obs noise 0.25 std"], abs=1e-4)
    with pytest.raises(RunError, match="normalized_noise_std must be a finite number > 0"):
        evaluate_run(run, EPISODES, normalized_noise_std=-1.0)


def test_sensor_noise_spares_the_structural_constants(experiment, first):
    _, _, _, root = experiment
    by = {(r["method"], r["condition"]): float(r["eval_return"]) for r in _rows(root)}
    structure = make_env(
        load_robot(ROOT / "robots/centipede-6.yaml"), "locomotion-frozen", 1, 0
    ).observation_structure
    first_joints = [m.joint_ids[0] for m in structure.modules]
    offsets = structure.local_index[first_joints][:, -3:]  # p_first - p_body of a module's first body: 0
    for method, run in _transfer_dirs(root).items():
        varying = varying_entries(load_run_checkpoint(run, checkpoint="latest").norm)
        assert not varying[offsets].any() and varying[structure.global_slice].any()
        noisy = [evaluate_run(run, EPISODES, checkpoint="latest", varying_noise_std=0.05) for _ in range(2)]
        assert noisy[0]["eval_return"] == noisy[1]["eval_return"]  # seeded
        assert noisy[0]["noised_entries"] == varying.sum() < structure.size
        assert noisy[0]["eval_return"] == pytest.approx(by[method, "sensor noise 0.05"], abs=1e-4)
        everywhere = evaluate_run(run, EPISODES, checkpoint="latest", options={"obs_noise_std": 0.05})
        assert everywhere["eval_return"] != noisy[0]["eval_return"]
    with pytest.raises(RunError, match="not both"):
        evaluate_run(run, EPISODES, normalized_noise_std=0.1, varying_noise_std=0.1)
    with pytest.raises(RunError, match="varying_noise_std must be a finite number > 0"):
        evaluate_run(run, EPISODES, varying_noise_std=float("nan"))


def test_noise_sensitivity_script_splits_the_noise_by_field(experiment):
    _, _, _, root = experiment
    spec = importlib.util.spec_from_file_location("noise", ROOT / "experiments/noise_sensitivity.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    run = _transfer_dirs(root)["memo"]
    rows = {r["noise on"]: r for r in script.sensitivity(run, 0.05, EPISODES)}
    varying = varying_entries(load_run_checkpoint(run, checkpoint="latest").norm)
    assert rows["every varying entry"]["entries"] == varying.sum()
    assert rows["every varying entry"]["eval_return"] == pytest.approx(
        evaluate_run(run, EPISODES, checkpoint="latest", varying_noise_std=0.05)["eval_return"], abs=1e-4
    )  # the same noise as the robustness table's sensor noise, masked the same way
    offsets = rows["joint body_position"]
    n_joints = len(load_robot(ROOT / "robots/centipede-6.yaml").partition.joints)
    assert offsets["entries"] == 3 * n_joints and offsets["z"].max() > 100  # constants: ~500 of their std
    assert "joint body_position, varying entries" in rows and "joint angle, varying entries" not in rows
    assert "| every varying entry |" in script.markdown(run, list(rows.values()), 0.05)


def test_memo_eval_takes_the_conditions_from_the_command_line(experiment, first):
    _, _, _, root = experiment
    run = _transfer_dirs(root)["memo"]
    by = {
        (r["method"], r["condition"]): float(r["eval_return"]) for r in _rows(root) if r["method"] == "memo"
    }
    common = ("eval", run, "--episodes", EPISODES, "--checkpoint", "latest")
    r = _cli(*common, "--sensor-noise", 0.05)
    assert r.exit_code == 0, r.output
    assert f"eval_return {by['memo', 'sensor noise 0.05']:.3f}" in r.output and "latest.pt" in r.output
    assert "under sensor noise 0.05 on " in r.output and " varying entries" in r.output
    joint = load_robot(ROOT / "robots/centipede-6.yaml").partition.joints[0]
    r = _cli(*common, "--actuator-strength", 0.5, "--broken-joint", joint, "--no-joint-velocities")
    assert r.exit_code == 0, r.output
    assert f"under drop_joint_velocities=True, actuator_strength=0.5, broken_joints=['{joint}']" in r.output
    clean = _cli(*common)
    assert f"eval_return {by['memo', 'clean']:.3f}" in clean.output and "under" not in clean.output
    bad = _cli(*common, "--broken-joint", "no/such/joint")
    assert bad.exit_code == 1 and "are not actuated joints" in bad.output
    assert "must be a finite number > 0" in _cli(*common, "--sensor-noise", -1).output


def test_a_moved_run_evaluates_on_its_own_copy_of_the_robot(experiment, tmp_path):
    _, _, _, root = experiment
    run = _transfer_dirs(root)["memo"]
    clean = evaluate_run(run, EPISODES, checkpoint="latest")
    moved = tmp_path / "moved"
    shutil.copytree(run, moved)
    config = moved / "config.yaml"
    config.write_text(config.read_text().replace(str(ROOT / "robots"), "/nowhere/robots"))
    assert "/nowhere/robots/centipede-6.yaml" in config.read_text()
    assert evaluate_run(moved, EPISODES, checkpoint="latest")["eval_return"] == clean["eval_return"]
    # a robot.xml this morphogen would not build from the run's spec.yaml: the run's own is used
    xml = moved / "robot" / "robot.xml"
    xml.write_text(xml.read_text().replace('name="seg1"', 'name="seg1_then"', 1))
    with pytest.warns(UserWarning, match="builds a robot.xml other than the run's"):
        robot = load_run_robot(moved, {})
    assert "seg1_then" in robot.xml and robot.spec.name == "centipede-6"


def test_memo_eval_keeps_its_checkpoint_and_latest_is_a_choice(experiment):
    _, _, _, root = experiment
    imitation = root / "pretrain" / "seed0" / "memo"  # imitation keeps best.pt beside latest.pt
    assert evaluate_run(imitation, 2)["checkpoint"] == "best.pt"
    assert evaluate_run(imitation, 2, checkpoint="latest")["checkpoint"] == "latest.pt"
    with pytest.raises(RunError, match="checkpoint must be one of"):
        evaluate_run(imitation, 2, checkpoint="newest")


def test_bad_options_are_a_clear_error(experiment):
    _, _, _, root = experiment
    run = _transfer_dirs(root)["memo"]
    with pytest.raises(RunError, match=r"unknown env options \['obs_noise'\]; valid: .*obs_noise_std"):
        evaluate_run(run, 2, options={"obs_noise": 0.1})
    with pytest.raises(RunError, match="actuator_strength must be >= 0"):
        evaluate_run(run, 2, options={"actuator_strength": -1.0})
    with pytest.raises(RunError, match=r"broken_joints \['no/such/joint'\] are not actuated joints"):
        evaluate_run(run, 2, options={"broken_joints": ["no/such/joint"]})


def test_unfinished_jobs_are_skipped_and_named(experiment, first):
    work, _, _, root = experiment
    spec = load_experiment(_spec(work, [0, 1]))  # the same experiment, planned with a second seed
    interrupted = root / "transfer" / "centipede-6" / "memo" / "seed1"
    interrupted.mkdir(parents=True)  # a run that started and has no done marker
    try:
        events = []
        path, skipped = rb.write_robustness(
            spec, "smoke", root, "t", EPISODES, progress=lambda p, i, n: events.append(p)
        )
    finally:
        interrupted.rmdir()
    assert dict(skipped) == {
        "transfer/centipede-6/memo/seed1": "not finished (no done marker)",
        "transfer/centipede-6/rl-mlp/seed1": "not started",
    }
    assert [e.skipped for e in events if e.skipped] == ["not finished (no done marker)", "not started"]
    text = path.read_text()
    assert "**Skipped: 2 transfer job(s) not finished**" in text
    assert "- transfer/centipede-6/memo/seed1: not finished (no done marker)" in text
    assert "| memo | 1/2 (incomplete) |" in text and "| rl-mlp | 1/2 (incomplete) |" in text
    assert all(e.evaluated == 0 for e in events)  # the finished seed came from its cache


def test_the_cli_prints_the_table_and_names_its_command(experiment, first):
    _, spec_path, _, root = experiment
    r = _cli(
        "experiment", "robustness", spec_path, "--scale", "smoke", "--root", root, "--episodes", EPISODES
    )
    assert r.exit_code == 0, r.output
    assert (
        f"Made by `memo experiment robustness {spec_path} --scale smoke --root {root} --episodes 4"
        in r.output
    )
    assert "| memo | 1/1 |" in r.output and "0 conditions evaluated, 6 cached" in r.output
    out = root.parent / "published"
    moved = _cli("experiment", "robustness", spec_path, "--scale", "smoke", "--root", root, "--episodes", EPISODES,
                 "--out", out)  # fmt: skip
    assert moved.exit_code == 0, moved.output
    assert "| memo | 1/1 |" in (out / "ROBUSTNESS.md").read_text() and (out / "robustness.csv").is_file()
    assert f"--out {out}" in (out / "ROBUSTNESS.md").read_text()
    assert f"per-seed rows in {out / 'robustness.csv'}" in " ".join(moved.output.split())
    empty = _cli("experiment", "robustness", spec_path, "--scale", "smoke", "--root", root / "none")
    assert empty.exit_code == 1 and "no finished transfer runs" in empty.output
    bad = _cli("experiment", "robustness", spec_path, "--root", root, "--scale", "smoke", "--episodes", 0)
    assert bad.exit_code == 1 and "--episodes must be >= 1" in bad.output


def test_broken_joints_draw():
    joints = tuple(f"j{i}" for i in range(70))
    picked = rb.broken_joints(joints, 0)
    assert len(picked) == 7 and picked == rb.broken_joints(joints, 0)  # the paper's 7 of 70
    assert list(picked) == sorted(picked, key=joints.index)  # in the robot's joint order
    assert rb.broken_joints(joints, 1) != picked
    assert len(rb.broken_joints(("a", "b", "c"), 0)) == 1  # at least one
    key = rb.cache_key(rb.conditions(joints, 0)[1], 100, 4, 0)
    assert key != rb.cache_key(rb.conditions(joints, 0)[1], 100, 8, 0)  # episodes in the key
    assert key != rb.cache_key(rb.conditions(joints, 0)[1], 200, 4, 0)  # so is the checkpoint step


def test_the_graph_baselines_transfers_are_evaluated_under_every_condition(tmp_path):
    """NerveNet and MetaMorph transfers (fine-tuned whole, the source's statistics) through the
    same evaluation: every condition of each has a row."""
    spec_path = tmp_path / "graph.yaml"
    spec_path.write_text(
        SPEC.format(robots=ROOT / "robots", seeds=[0])
        .replace("name: tiny-robust", "name: tiny-graph")
        .replace("methods: [memo, rl-mlp]", "methods: [nervenet, metamorph]")
    )
    spec, root = load_experiment(spec_path), tmp_path / "root"
    for job in plan(spec, "smoke", root):
        r = _cli(*job.args, "--quiet")
        assert r.exit_code == 0, r.output
        (root / job.name / DONE_MARKER).write_text(
            json.dumps(JobResult(job.name, True, False, 0.0, 0.0, "").__dict__)
        )
    path, skipped = rb.write_robustness(spec, "smoke", root, "t", 2)
    assert skipped == []
    assert {(r["method"], r["condition"]) for r in _rows(root)} == {
        (m, c) for m in ("nervenet", "metamorph") for c in CONDITIONS
    }
    text = path.read_text()
    assert "| nervenet | 1/1 | 512 |" in text and "| metamorph | 1/1 | 512 |" in text
