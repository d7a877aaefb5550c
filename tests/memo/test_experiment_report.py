"""The report's arithmetic on hand-made curves (final window, smoothed crossing, the ratio and
its bound) and the written report (incomplete seeds, variants, commits) on synthetic runs."""

import json
import re
from pathlib import Path

import numpy as np
import pytest

from memo.errors import RunError
from memo.experiments import report, reporting
from memo.experiments.plan import Job, plan
from memo.experiments.runner import DONE_MARKER, JobResult, code_commit
from memo.experiments.spec import ExperimentSpec, load_experiment

ROOT = Path(__file__).resolve().parents[2]
EXPERIMENTS = ROOT / "experiments"


def test_steps_to_reach_first_crossing():
    steps = np.array([0, 100, 200, 300, 400])
    values = np.array([0.0, 1.0, 3.0, 2.0, 5.0])
    assert report.steps_to_reach(steps, values, 3.0) == 200  # reaching counts, not only exceeding
    assert report.steps_to_reach(steps, values, 2.5) == 200
    assert report.steps_to_reach(steps, values, 4.0) == 400  # the dip at 300 does not count
    assert report.steps_to_reach(steps, values, 6.0) is None


def test_mean_curve_interpolates_seeds_on_one_grid():
    a = (np.array([0.0, 100.0]), np.array([0.0, 10.0]))
    b = (np.array([0.0, 50.0, 100.0]), np.array([2.0, 2.0, 2.0]))
    c = report.mean_curve([a, b], points=3)
    np.testing.assert_allclose(c.steps, [0, 50, 100])
    np.testing.assert_allclose(c.mean, [1.0, 3.5, 6.0])
    np.testing.assert_allclose(c.std, [1.0, 1.5, 4.0])


def _curve(steps, values):
    steps, values = np.asarray(steps, float), np.asarray(values, float)
    return report.Curve(steps=steps, mean=values, std=np.zeros_like(values), seeds=3)


def _run(values, every=100):
    """A one-seed raw run logged every `every` steps, from `every`."""
    values = np.asarray(values, float)
    return np.arange(1, len(values) + 1) * float(every), values


def test_final_return_is_the_mean_of_the_last_ten_rollouts_per_seed():
    # last 10 rollouts average to 5.0 (4 and 6 alternating), the last point is 6.0
    a = _run([0.0] * 10 + [4.0, 6.0] * 5)
    b = _run([0.0] * 10 + [2.0] * 9 + [11.0])  # last 10: (9 * 2 + 11) / 10 = 2.9; last point 11
    c = report.mean_curve([a, b])
    assert report.FINAL_WINDOW == 10
    assert c.finals == pytest.approx((5.0, 2.9))
    assert report.final_return(c) == pytest.approx(3.95)
    assert report.final_std(c) == pytest.approx(1.05)  # std over the two seeds' finals
    assert c.mean[-1] == pytest.approx(8.5)  # what the old "last points" reading was near


def test_trailing_mean_averages_what_there_is_at_the_start():
    np.testing.assert_allclose(report.trailing_mean(np.array([2.0, 4.0, 6.0]), 2), [2.0, 3.0, 5.0])
    np.testing.assert_allclose(report.trailing_mean(np.arange(12.0))[[0, 9, 11]], [0.0, 4.5, 6.5])


def test_crossing_is_read_on_the_smoothed_curve():
    # one lucky rollout at step 300 reaches 10, but the 10-rollout average gets there only later
    values = [0.0, 0.0, 10.0] + [10.0] * 20
    steps, v = _run(values)
    c = report.mean_curve([(steps, v)])
    assert report.steps_to_reach(c.steps, c.mean, 5.0) == 300  # raw: the spike counts
    # smoothed, trailing mean of the last <= 10 rollouts: k = 4 -> 20 / 4 = 5; k = 11 -> 90 / 10 = 9;
    # k = 12 -> 10 (rollouts 3..12 are all 10s)
    assert report.first_crossing(c, 5.0) == 400
    assert report.first_crossing(c, 9.0) == 1100
    assert report.first_crossing(c, 10.0) == 1200


def test_a_baseline_stopped_after_a_few_rollouts_is_not_the_best_baseline():
    memo, rl_mlp = _run([0.0] + [5.0] * 29), _run([0.0] * 10 + [4.0] * 20)
    interrupted = _run([9.0] * 3)  # a high start, then nothing: its "final" is its first rollouts
    curves = {
        m: report.mean_curve([r])
        for m, r in (("memo", memo), ("rl-mlp", rl_mlp), ("rl-modular", interrupted))
    }
    assert report.best_baseline(curves) == "rl-mlp"
    alone = {"memo": curves["memo"], "rl-modular": curves["rl-modular"]}
    assert report.best_baseline(alone) == "rl-modular"  # none ran as far: all compete


def test_ratio_definition_on_a_constructed_example():
    # rl-mlp: 0 for 10 rollouts, then 4: final 4.0, its smoothed curve first reaches 4 at 2000
    # (rollouts 11..20 all 4), whole budget 3000. rl-modular: final 1.0.
    # memo: 0, then 8 from rollout 3 on: trailing mean of k rollouts = 8 (k - 2) / k >= 4 first at k = 4.
    rl_mlp = _run([0.0] * 10 + [4.0] * 20)
    rl_modular = _run([1.0] * 30)
    memo = _run([0.0, 0.0] + [8.0] * 28)
    curves = {
        m: report.mean_curve([r]) for m, r in (("rl-mlp", rl_mlp), ("rl-modular", rl_modular), ("memo", memo))
    }
    rows, best, ratio = report.comparison(curves)
    assert best == "rl-mlp" and ratio.baseline == "rl-mlp"
    assert ratio.target == pytest.approx(4.0) and ratio.budget == 3000
    by = {r.method: r for r in rows}
    assert by["memo"].steps_to_best_baseline == 400 == ratio.memo_steps
    assert by["rl-mlp"].steps_to_best_baseline == 2000 == ratio.baseline_steps
    assert by["rl-modular"].steps_to_best_baseline is None
    assert ratio.value == pytest.approx(3000 / 400) and not ratio.bound  # the paper's: budget / MeMo's
    assert ratio.crossing == pytest.approx(2000 / 400)  # first crossing vs first crossing
    assert ratio.resolution == 100
    table = report.markdown_table("t", rows, best, ratio, "budget")
    assert "| memo | 8.00 +- 0.00 | 1 | 400 |" in table and "| never |" in table
    assert "**7.50x**" in table and "first crossing vs first crossing" in table.lower()
    assert "5.00x" in table and "**5.00x**" not in table  # the second ratio: its own name, never bold
    assert "one rollout = 100 env steps" in table
    assert "mean of the last 10 rollouts per seed, then mean +- std over 1 seed (" in table


def test_ratio_is_the_same_function_for_hand_made_curves():
    steps = np.arange(1, 21) * 100.0
    curves = {"rl-mlp": _curve(steps, [0] * 10 + [4] * 10), "memo": _curve(steps, [0] + [8] * 19)}
    assert report.sample_efficiency(curves).value == pytest.approx(2000 / 200)


def test_a_ratio_that_is_only_a_bound_is_printed_as_one_and_not_bold():
    rl_mlp = _run([0.0] * 20 + [1.0] * 28, every=256)  # final 1.0, budget 48 * 256
    memo = _run([5.0] * 48, every=256)  # above 1.0 from its first logged rollout
    curves = {"memo": report.mean_curve([memo]), "rl-mlp": report.mean_curve([rl_mlp])}
    rows, best, ratio = report.comparison(curves)
    assert ratio.bound and ratio.value == pytest.approx(48.0)
    text = report.format_ratio(ratio)
    assert text.startswith(">= 48.00x (a bound: MeMo's first logged rollout already reaches it")
    assert "the log's resolution is 256 steps" in text
    table = report.markdown_table("t", rows, best, ratio, "budget")
    assert "**48.00x**" not in table and ">= 48.00x (a bound" in table
    assert ": 48.00x" not in table  # never as a plain number
    assert report.format_ratio(ratio, markdown=False) == text


def test_ratio_undefined_when_memo_never_reaches_the_best_baseline():
    steps = [0, 100, 200, 300]
    curves = {"rl-modular": _curve(steps, [0, 5, 9, 10]), "memo": _curve(steps, [0, 1, 2, 3])}
    _, best, ratio = report.comparison(curves)
    assert best == "rl-modular" and ratio.value is None
    assert "not defined (MeMo never reached" in report.format_ratio(ratio)


def test_memo_against_each_baseline_when_the_best_is_out_of_reach():
    # nervenet ends at 10, out of MeMo's reach; rl-mlp ends at 4 (budget 3000); MeMo (0, 0, then
    # 8) first reaches 4 on its smoothed curve at 400 (as in the constructed example above).
    curves = {
        m: report.mean_curve([r])
        for m, r in (
            ("nervenet", _run([10.0] * 30)),
            ("rl-mlp", _run([0.0] * 10 + [4.0] * 20)),
            ("memo", _run([0.0, 0.0] + [8.0] * 28)),
        )
    }
    rows, best, ratio = report.comparison(curves)
    assert best == "nervenet" and ratio.value is None
    against = report.ratios_by_baseline(curves)
    assert list(against) == ["nervenet", "rl-mlp"]  # best first
    assert against["nervenet"].value is None and "nervenet's final return" in against["nervenet"].reason
    assert against["rl-mlp"].value == pytest.approx(3000 / 400) and against["rl-mlp"].memo_steps == 400
    table = report.markdown_table("t", rows, best, ratio, "budget", against=against)
    assert "not defined (MeMo never reached the best baseline's final return)" in table
    assert "| nervenet | 10.00 | never | not defined |" in table
    assert "| rl-mlp | 4.00 | 400 | 7.50x |" in table and "**7.50x**" not in table
    # one baseline: its ratio above is the whole story, no second table
    alone = {m: curves[m] for m in ("rl-mlp", "memo")}
    rows, best, ratio = report.comparison(alone)
    table = report.markdown_table("t", rows, best, ratio, "budget", against=report.ratios_by_baseline(alone))
    assert "against each baseline" not in table and "**7.50x**" in table
    assert report.ratios_by_baseline({"rl-mlp": curves["rl-mlp"]}) == {}  # no MeMo run


def test_memo_against_its_ablations_in_final_return_and_steps():
    # memo-no-noise ends at 4 (budget 3000), reached by MeMo's smoothed curve at 400; memo-l1
    # ends at 10, above MeMo's 8: never reached, and MeMo's final is 2 below it.
    curves = {
        m: report.mean_curve([r])
        for m, r in (
            ("rl-mlp", _run([0.0] * 10 + [4.0] * 20)),
            ("memo-no-noise", _run([0.0] * 10 + [4.0] * 20)),
            ("memo-l1", _run([10.0] * 30)),
            ("memo", _run([0.0, 0.0] + [8.0] * 28)),
        )
    }
    ablations = report.ratios_by_ablation(curves)
    assert list(ablations) == ["memo-l1", "memo-no-noise"]  # the best ablation first; rl-mlp is none
    assert ablations["memo-no-noise"].value == pytest.approx(3000 / 400)
    rows, best, ratio = report.comparison(curves)
    assert best == "rl-mlp"  # an ablation is never the best baseline
    table = report.markdown_table("t", rows, best, ratio, "budget", ablations=ablations)
    assert "| memo-l1 | 10.00 | -2.00 | never | not defined |" in table
    assert "| memo-no-noise | 4.00 | +4.00 | 400 | 7.50x |" in table
    assert report.ratios_by_ablation({"memo": curves["memo"], "rl-mlp": curves["rl-mlp"]}) == {}
    assert "against its ablations" not in report.markdown_table(
        "t", rows, best, ratio, "budget", ablations={}
    )


def test_demo_uses_the_shared_ratio(tmp_path):
    from memo.demo import DemoResult, table

    memo = _run([5.0] * 48, every=256)
    curves = {"memo": report.mean_curve([memo]), "rl-mlp": report.mean_curve([_run([1.0] * 48, every=256)])}
    rows, _, ratio = report.comparison(curves)
    result = DemoResult(tmp_path, rows, ratio.value, tmp_path, tmp_path, tmp_path, ratio.bound, ratio)
    text = table(result)
    assert "steps to reach" in text and ">= 48.00x (a bound" in text and "**" not in text
    assert report.format_ratio(ratio) in text


def test_plan_shares_pretraining_and_orders_dependencies(tmp_path):
    spec = load_experiment(EXPERIMENTS / "centipede-6-to-12.yaml")
    jobs = plan(spec, "smoke", tmp_path)
    names = [j.name for j in jobs]
    assert len(names) == len(set(names))
    by = {j.name: j for j in jobs}
    pretrain = [j for j in jobs if not j.robot]
    experts = [j for j in pretrain if j.args[0] == "train" and "mlp" in j.args]
    assert len(experts) == len(spec.seeds)  # one expert per seed, for memo and both ablations
    for method in ("memo", "memo-no-noise", "memo-l1"):
        imitations = [j for j in pretrain if j.method == method]
        assert len(imitations) == len(spec.seeds)
        assert all(len(j.after) == 1 and by[j.after[0]] in experts for j in imitations)
    transfers = [j for j in jobs if j.robot]
    assert len(transfers) == len(spec.methods) * len(spec.seeds)
    for i, job in enumerate(jobs):  # every dependency is listed before its dependant
        assert all(dep in names[:i] for dep in job.after)
    rl_mlp = [j for j in transfers if j.method == "rl-mlp"]
    assert all(j.after == () and j.args[0] == "train" for j in rl_mlp)  # from scratch: no pretraining


EARLIER_METHODS = ("memo", "rl-mlp", "rl-modular", "memo-no-noise", "memo-l1")


@pytest.mark.parametrize("name", ["centipede-6-to-12", "factorial/factorial-centipede-6-to-12"])
def test_plan_of_the_jacobian_and_rl_noise_ablations_leaves_every_other_job_as_it_was(name, tmp_path):
    spec = load_experiment(EXPERIMENTS / f"{name}.yaml")
    earlier = [m for m in EARLIER_METHODS if m in spec.methods]
    before = plan(spec.model_copy(update={"methods": tuple(earlier)}), "cpu", tmp_path)
    after = plan(
        spec.model_copy(update={"methods": (*earlier, "memo-jacobian", "rl-modular-noise")}), "cpu", tmp_path
    )
    by = {j.name: j for j in after}
    assert [j for j in after if j.name in {b.name for b in before}] == before  # same jobs, same order
    for method, twin in (("memo-jacobian", "memo"), ("rl-modular-noise", "rl-modular")):
        # one pretraining per distinct command, as its twin's (variants share the same ones)
        count = [sum(j.method == m and not j.robot for j in after) for m in (method, twin)]
        assert count[0] == count[1] >= len(spec.seeds)
    for job in (j for j in after if j.method == "memo-jacobian" and not j.robot):
        assert job.args[job.args.index("--ablation") + 1] == "jacobian"
        assert by[job.after[0]].args[:3] == ("train", str(spec.robot_path(spec.train_robot)), "--policy")
    rl = {(j.seed, j.variant): j for j in after if j.method == "rl-modular" and not j.robot}
    for job in (j for j in after if j.method == "rl-modular-noise" and not j.robot):
        # RL (Modular)'s pretraining with the master noise of imitation (1.0)
        assert job.args[:-2] == (*rl[job.seed, job.variant].args[:-2], "--master-noise", "1.0")
        assert job.name != rl[job.seed, job.variant].name
    rl_t = {(j.seed, j.variant, j.robot): j for j in after if j.method == "rl-modular" and j.robot}
    for job in (j for j in after if j.method == "rl-modular-noise" and j.robot):
        # its transfer: RL (Modular)'s (a new master, no noise, modules frozen), from its own run
        twin = rl_t[job.seed, job.variant, job.robot]
        strip = lambda a: [x for i, x in enumerate(a) if i == 0 or a[i - 1] not in ("--from", "--out")]  # noqa: E731
        assert strip(job.args) == strip(twin.args) and "--master-noise" not in job.args
        assert job.after == (by[job.after[0]].name,) and by[job.after[0]].method == "rl-modular-noise"


def test_bad_spec_names_the_file_and_field(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        "name: x\ntrain_robot: nowhere.yaml\ntransfer_robots: []\ntask: t\nmethods: [magic]\nseeds: [0]\nscales: {}\n"
    )
    with pytest.raises(RunError) as err:
        load_experiment(bad)
    msg = str(err.value)
    assert str(bad) in msg and "transfer_robots" in msg and "methods.0" in msg


def test_a_misspelt_spec_field_is_named_first_with_the_fix(tmp_path):
    """A typo'd key comes before the errors it causes, with the field it probably meant; a
    wrong value says what was given and, for a name, the close one; a scalar where a list goes
    says so in YAML's terms; a union's member labels stay out of the path."""
    bad = tmp_path / "typos.yaml"
    bad.write_text(
        f"name: x\ntrain_robot: {ROOT / 'robots/centipede-6.yaml'}\ntask: locomotion-frozen\n"
        "transfer_robot: [a.yaml]\nmethods: [memo, rl_mlp]\nseeds: 0\n"
        "scales:\n  smoke: {expert_step: 2048, imitation_iterations: -2, transfer_steps: 3000}\n"
    )
    with pytest.raises(RunError) as err:
        load_experiment(bad)
    lines = str(err.value).splitlines()
    unknown = [i for i, line in enumerate(lines) if "unknown key" in line]
    assert unknown == [0, 1], lines  # before "no transfer target", which the typo causes
    assert any("transfer_robot: unknown key; did you mean 'transfer_robots'?" in line for line in lines[:2])
    assert any(
        "scales.smoke.expert_step: unknown key; did you mean 'expert_steps'?" in line for line in lines[:2]
    )
    assert all(
        "source" not in line.split("allowed here:")[-1] for line in lines[:2]
    )  # the loader's own fields
    assert f"{bad}: methods.1: " in str(err.value) and "(got 'rl_mlp'); did you mean 'rl-mlp'?" in str(
        err.value
    )
    assert f"{bad}: seeds: must be a list, e.g. [0, 1, 2]" in str(err.value) and "(got 0)" in str(err.value)
    assert "scales.smoke.imitation_iterations: Input should be greater than 0 (got -2)" in str(err.value)
    bad.write_text(
        f"name: x\ntrain_robot: {ROOT / 'robots/centipede-6.yaml'}\ntask: locomotion-frozen\n"
        "transfer_robots: [{robot: a.yaml, brokn_joints: [j]}]\nmethods: [memo]\nseeds: [0]\n"
        "scales:\n  smoke: {expert_steps: 2048, imitation_iterations: 2, transfer_steps: 3000}\n"
    )
    with pytest.raises(RunError) as err:
        load_experiment(bad)
    assert str(err.value) == (
        f"{bad}: transfer_robots.0.brokn_joints: unknown key; did you mean 'broken_joints'? "
        "allowed here: broken_joints, name, robot"
    )


def test_unknown_scale_is_an_error():
    spec = load_experiment(EXPERIMENTS / "worm-6-to-10.yaml")
    assert isinstance(spec, ExperimentSpec)
    with pytest.raises(RunError, match="no scale 'huge'"):
        spec.budget("huge")


@pytest.mark.parametrize("path", sorted(EXPERIMENTS.glob("*.yaml")), ids=lambda p: p.stem)
def test_every_shipped_spec_loads_and_plans_at_every_scale(path, tmp_path):
    spec = load_experiment(path)
    robot = spec.robot_path(spec.train_robot)
    assert spec.name == path.stem and (robot.is_file() or (robot / "partition.json").is_file())
    for scale in ("smoke", "cpu", "paper"):
        jobs = plan(spec, scale, tmp_path / spec.name / scale)  # the layout pretraining_from needs
        transfers = [j for j in jobs if j.robot]
        variants = len(spec.variants) or 1
        assert len(transfers) == len(spec.methods) * len(spec.seeds) * len(spec.targets()) * variants


# --- the written report, on synthetic experiment roots ---------------------------------------


def _spec(tmp_path, seeds=(0, 1, 2), variants="") -> ExperimentSpec:
    path = tmp_path / "synthetic.yaml"
    path.write_text(
        f"name: synthetic\ntrain_robot: {ROOT / 'robots/centipede-6.yaml'}\n"
        f"transfer_robots: [{ROOT / 'robots/centipede-12.yaml'}]\ntask: locomotion-frozen\n"
        f"methods: [memo, rl-mlp]\nseeds: {list(seeds)}\n"
        "scales:\n  smoke: {expert_steps: 2048, imitation_iterations: 2, transfer_steps: 3000}\n" + variants
    )
    return load_experiment(path)


def _write_run(root, job, values, every=100, done=True, commit="abc123"):
    run = root / job.name
    run.mkdir(parents=True, exist_ok=True)
    lines = ["update,steps,eval_return"] + [f"{i + 1},{(i + 1) * every},{v}" for i, v in enumerate(values)]
    (run / "metrics.csv").write_text("\n".join(lines) + "\n")
    if done:
        marker = {"name": job.name, "ok": True, "resumed": False, "wall_s": 1.0, "cpu_s": 1.0, "log": ""}
        if commit is not None:
            marker["commit"] = commit
        (run / DONE_MARKER).write_text(json.dumps(marker))


def _transfers(spec, root):
    return [j for j in plan(spec, "smoke", root) if j.robot]


def test_report_marks_incomplete_seeds_and_names_the_commit(tmp_path):
    spec, root = _spec(tmp_path), tmp_path / "exp"
    for job in _transfers(spec, root):
        if job.method == "rl-mlp":
            _write_run(root, job, [0.0] * 10 + [4.0] * 20)
        elif job.seed == 0:
            _write_run(root, job, [0.0, 0.0] + [8.0] * 28)
        elif job.seed == 1:  # interrupted: fewer rollouts, no done marker
            _write_run(root, job, [0.0, 0.0] + [8.0] * 13, done=False)
        # seed 2 of memo: missing
    text = reporting.write_report(spec, "smoke", root, "test").read_text()
    head = text.split("### ")[0]
    assert "Warning: this experiment is incomplete" in head and "memo: 1/3 seeds finished" in head
    assert "Runs made at commit(s): `abc123` (4 transfer runs)." in head
    assert text.count("Runs made at") == 1  # one target: the head's line alone
    assert "| memo | 8.00 +- 0.00 | 2 | 1/3 (incomplete) | 1,500 |" in text
    assert "| rl-mlp | 4.00 +- 0.00 | 3 | 3/3 | 3,000 |" in text
    assert "seeds end at different steps (3,000, 1,500)" in text and "common range up to 1,500" in text
    assert "Methods end at different steps" in text
    assert (root / "report/centipede-12.png").is_file() and (root / "report/centipede-12.csv").is_file()


def test_report_of_one_spec_goes_where_out_says(tmp_path):
    """`memo experiment report SPEC --out DIR` writes the report to DIR, not beside the runs."""
    from typer.testing import CliRunner

    from memo.cli import app

    spec, root, out = _spec(tmp_path, seeds=(0,)), tmp_path / "exp", tmp_path / "published"
    for job in _transfers(spec, root):
        _write_run(root, job, [1.0] * 30)
    args = ["experiment", "report", spec.source, "--scale", "smoke", "--root", str(root), "--out", str(out)]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    assert (out / "REPORT.md").is_file() and (out / "centipede-12.png").is_file()
    assert f"--out {out}" in (out / "REPORT.md").read_text()
    assert not (root / "report").exists()


def test_report_flags_different_commits_and_old_markers(tmp_path):
    spec, root = _spec(tmp_path, seeds=(0,)), tmp_path / "exp"
    memo, rl = sorted(_transfers(spec, root), key=lambda j: j.method)
    _write_run(root, memo, [8.0] * 30, commit="aaa")
    _write_run(root, rl, [4.0] * 30, commit=None)  # a marker written before commits were recorded
    text = reporting.write_report(spec, "smoke", root, "test").read_text()
    assert "**Runs made at different commits**" in text and "`aaa` (1 transfer run)" in text
    assert f"`{reporting.UNKNOWN_COMMIT}` (1 transfer run)" in text
    assert "Warning" not in text  # every planned seed finished


def test_report_with_variants_has_one_table_per_variant_and_an_overview(tmp_path):
    spec, root = (
        _spec(tmp_path, seeds=(0, 1), variants="variants: {short: {}, long: {preset: old}}\n"),
        tmp_path / "exp",
    )
    jobs = plan(spec, "smoke", root)
    for job in jobs:
        if job.robot and job.method == "rl-mlp":
            _write_run(root, job, [0.0] * 10 + [4.0] * 20)
        elif job.robot:
            _write_run(root, job, [0.0, 0.0] + [8.0 if job.variant == "short" else 2.0] * 28)
    groups = reporting.transfer_groups(jobs, spec.methods)
    assert list(groups) == [("short", "centipede-12"), ("long", "centipede-12")]
    assert list(groups["short", "centipede-12"]) == ["memo", "rl-mlp"]
    assert [j.seed for j in groups["long", "centipede-12"]["memo"]] == [0, 1]
    text = reporting.write_report(spec, "smoke", root, "test").read_text()
    assert "## Overview by variant" in text
    assert "| variant | memo | rl-mlp | best baseline |" in text
    assert "| short | 8.00 +- 0.00 | 4.00 +- 0.00 | rl-mlp | **7.50x** | 5.00x |" in text
    assert "| long | 2.00 +- 0.00 | 4.00 +- 0.00 | rl-mlp | not defined (MeMo never reached" in text
    assert text.count("### short: centipede-6 -> centipede-12") == 1
    assert text.count("### long: centipede-6 -> centipede-12") == 1
    assert (root / "report/short-centipede-12.png").is_file()
    assert (root / "report/long-centipede-12.csv").is_file()


def test_transfer_groups_keys_by_variant_robot_method():
    jobs = [
        Job(f"t/{v}/{r}/{m}/{s}", (), method=m, seed=s, robot=r, variant=v)
        for v in ("a", "b")
        for r in ("r1", "r2")
        for m in ("rl-mlp", "memo")
        for s in (0, 1)
    ] + [Job("pretrain/x", (), method="memo")]  # not a transfer: no robot
    groups = reporting.transfer_groups(jobs, ("memo", "rl-mlp"))
    assert list(groups) == [("a", "r1"), ("a", "r2"), ("b", "r1"), ("b", "r2")]
    assert list(groups["b", "r2"]) == ["memo", "rl-mlp"]  # spec order, not plan order
    assert [j.name for j in groups["b", "r2"]["memo"]] == ["t/b/r2/memo/0", "t/b/r2/memo/1"]


def test_spec_without_variants_has_no_overview(tmp_path):
    spec, root = _spec(tmp_path, seeds=(0,)), tmp_path / "exp"
    for job in _transfers(spec, root):
        _write_run(root, job, [8.0 if job.method == "memo" else 4.0] * 30)
    text = reporting.write_report(spec, "smoke", root, "test").read_text()
    assert "Overview" not in text and text.count("### ") == 1 and "sample-efficiency ratio" in text


def test_report_without_runs_is_an_error(tmp_path):
    with pytest.raises(RunError, match="run `memo experiment run` first"):
        reporting.write_report(_spec(tmp_path), "smoke", tmp_path / "exp", "test")


def test_code_commit_of_this_checkout_and_outside_one(tmp_path):
    commit = code_commit()
    if (ROOT / ".git").exists():
        assert commit is not None and re.fullmatch(r"[0-9a-f]{40}(-dirty)?", commit)
    assert code_commit(tmp_path) is None
    result = JobResult("x", True, False, 0.0, 0.0, "")
    assert result.commit is None  # old markers (no commit field) still read


def test_code_commit_is_dirty_for_code_not_for_the_runs_committed_beside_it(tmp_path):
    import subprocess

    def git(*args):
        subprocess.run(["git", "-C", str(tmp_path), *args], check=True, capture_output=True)

    (tmp_path / "memo").mkdir()
    (tmp_path / "experiments/runs/x").mkdir(parents=True)
    (tmp_path / "memo/code.py").write_text("a = 1\n")
    (tmp_path / "experiments/runs/x/metrics.csv").write_text("update\n")
    git("init", "-q")
    git("add", "-A")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "x")
    clean = code_commit(tmp_path / "memo")
    assert clean is not None and not clean.endswith("-dirty")
    (tmp_path / "experiments/runs/x/metrics.csv").write_text("update\n1\n")  # a run logging
    (tmp_path / "experiments/runs/y").mkdir()
    (tmp_path / "experiments/runs/y/config.yaml").write_text("seed: 0\n")
    assert code_commit(tmp_path / "memo") == clean
    (tmp_path / "memo/code.py").write_text("a = 2\n")
    assert code_commit(tmp_path / "memo") == clean + "-dirty"


def test_report_gives_the_success_rate_when_runs_log_one(tmp_path):
    spec, root = _spec(tmp_path, seeds=(0, 1)), tmp_path / "exp"
    for job in _transfers(spec, root):
        _write_run(root, job, [4.0] * 30)
        rate = 0.5 if job.method == "memo" else 0.0
        rows = [f"{i + 1},{(i + 1) * 100},4.0,{rate if i >= 20 else 1.0}" for i in range(30)]  # last 10 count
        (root / job.name / "metrics.csv").write_text(
            "update,steps,eval_return,success_rate\n" + "\n".join(rows) + "\n"
        )
    text = reporting.write_report(spec, "smoke", root, "test").read_text()
    assert "| memo | 50% +- 0% | 2 |" in text and "| rl-mlp | 0% +- 0% | 2 |" in text
    plain = _spec(tmp_path / "p", seeds=(0,)) if (tmp_path / "p").mkdir() is None else None
    for job in _transfers(plain, tmp_path / "p" / "exp"):
        _write_run(tmp_path / "p" / "exp", job, [4.0] * 30)
    assert (
        "Success rate" not in reporting.write_report(plain, "smoke", tmp_path / "p" / "exp", "t").read_text()
    )


def test_job_status_starts_over_a_checkpoint_resume_would_refuse(tmp_path):
    import torch

    from memo.experiments.runner import job_status
    from memo.runs import CHECKPOINT_FORMAT

    spec, root = _spec(tmp_path, seeds=(0,)), tmp_path / "exp"
    job = _transfers(spec, root)[0]
    assert job_status(root, job) == "new"
    ckpt = root / job.name / "checkpoints" / "latest.pt"
    ckpt.parent.mkdir(parents=True)
    state = {"policy_config": {}, "policy": {}, "normalizer": {}, "robot": {}}
    torch.save({**state, "format": CHECKPOINT_FORMAT}, ckpt)
    assert job_status(root, job) == "interrupted"
    torch.save(state, ckpt)  # an earlier memo's checkpoint: --resume refuses it
    assert job_status(root, job) == "stillborn"
    _write_run(root, job, [1.0] * 3)
    assert job_status(root, job) == "done"


def test_a_task_file_is_relative_to_the_spec_and_a_missing_one_is_named(tmp_path):
    (tmp_path / "tasks").mkdir()
    (tmp_path / "tasks" / "slow.yaml").write_text("extends: locomotion-flat\nframe_skip: 8\n")
    text = (
        f"name: t\ntrain_robot: {ROOT / 'robots/centipede-6.yaml'}\n"
        f"transfer_robots: [{ROOT / 'robots/centipede-8.yaml'}]\ntask: tasks/slow.yaml\n"
        "methods: [rl-mlp]\nseeds: [0]\nscales:\n  smoke: {expert_steps: 2048, imitation_iterations: 2, transfer_steps: 2048}\n"
    )
    (tmp_path / "spec.yaml").write_text(text)
    assert load_experiment(tmp_path / "spec.yaml").task == str((tmp_path / "tasks" / "slow.yaml").resolve())
    (tmp_path / "bad.yaml").write_text(text.replace("tasks/slow.yaml", "tasks/none.yaml"))
    with pytest.raises(RunError, match=r"bad.yaml: task: 'tasks/none.yaml' is neither a built-in task"):
        load_experiment(tmp_path / "bad.yaml")
