"""The report's arithmetic on hand-made curves: steps to reach, mean curves, the ratio."""

from pathlib import Path

import numpy as np
import pytest

from memo.errors import RunError
from memo.experiments import report
from memo.experiments.plan import plan
from memo.experiments.spec import ExperimentSpec, load_experiment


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


def test_comparison_ratio_against_best_baseline():
    steps = [0, 100, 200, 300, 400, 500]
    curves = {
        # final (mean of last 3) = 4.0; first reaches 4.0 at 300
        "rl-mlp": _curve(steps, [0, 1, 2, 4, 4, 4]),
        # final 2.0: the weaker baseline
        "rl-modular": _curve(steps, [0, 1, 2, 2, 2, 2]),
        # reaches 4.0 at 100: the best baseline spent its whole budget (500) getting there
        "memo": _curve(steps, [0, 4, 5, 6, 6, 6]),
    }
    rows, best, ratio = report.comparison(curves)
    assert best == "rl-mlp"
    by = {r.method: r for r in rows}
    assert by["memo"].steps_to_best_baseline == 100
    assert by["rl-mlp"].steps_to_best_baseline == 300
    assert by["rl-modular"].steps_to_best_baseline is None
    assert ratio == pytest.approx(5.0)  # the paper's ratio: baseline budget 500 / MeMo's 100
    table = report.markdown_table("t", rows, best, ratio, "budget")
    assert "| memo | 6.00 +- 0.00 | 3 | 100 |" in table and "5.00x" in table and "| never |" in table


def test_ratio_undefined_when_memo_never_reaches_the_best_baseline():
    steps = [0, 100, 200, 300]
    curves = {"rl-modular": _curve(steps, [0, 5, 9, 10]), "memo": _curve(steps, [0, 1, 2, 3])}
    _, best, ratio = report.comparison(curves)
    assert best == "rl-modular" and ratio is None


def test_plan_shares_pretraining_and_orders_dependencies(tmp_path):
    spec = load_experiment("experiments/centipede-6-to-12.yaml")
    jobs = plan(spec, "smoke", tmp_path)
    names = [j.name for j in jobs]
    assert names.count("pretrain/expert") == 1  # one expert for memo and both ablations
    assert {"pretrain/memo", "pretrain/memo-no-noise", "pretrain/memo-l1", "pretrain/rl-modular"} <= set(
        names
    )
    transfers = [j for j in jobs if j.name.startswith("transfer/")]
    assert len(transfers) == len(spec.methods) * len(spec.seeds)
    for i, job in enumerate(jobs):  # every dependency is listed before its dependant
        assert all(dep in names[:i] for dep in job.after)
    rl_mlp = [j for j in transfers if j.method == "rl-mlp"]
    assert all(j.after == () and j.args[0] == "train" for j in rl_mlp)  # from scratch: no pretraining


def test_bad_spec_names_the_file_and_field(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        "name: x\ntrain_robot: nowhere.yaml\ntransfer_robots: []\ntask: t\nmethods: [magic]\nseeds: [0]\nscales: {}\n"
    )
    with pytest.raises(RunError) as err:
        load_experiment(bad)
    msg = str(err.value)
    assert str(bad) in msg and "transfer_robots" in msg and "methods.0" in msg


def test_unknown_scale_is_an_error():
    spec = load_experiment("experiments/worm-6-to-10.yaml")
    assert isinstance(spec, ExperimentSpec)
    with pytest.raises(RunError, match="no scale 'huge'"):
        spec.budget("huge")


@pytest.mark.parametrize("path", sorted(Path("experiments").glob("*.yaml")), ids=lambda p: p.stem)
def test_every_shipped_spec_loads_and_plans_at_every_scale(path, tmp_path):
    spec = load_experiment(path)
    assert spec.name == path.stem and spec.robot_path(spec.train_robot).is_file()
    for scale in ("smoke", "cpu", "paper"):
        jobs = plan(spec, scale, tmp_path)
        transfers = [j for j in jobs if j.name.startswith("transfer/")]
        assert len(transfers) == len(spec.methods) * len(spec.seeds) * len(spec.transfer_robots)
