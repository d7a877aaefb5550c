"""Transfer targets beyond one robot: task transfer (`transfer_tasks:`), a damaged robot
(`broken_joints:`), the zero-shot evaluation every transfer writes, and the overview report
across specs."""

import json
import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest
import torch

from memo.errors import RunError
from memo.experiments import overview, report, reporting
from memo.experiments.plan import plan
from memo.experiments.runner import DONE_MARKER
from memo.experiments.spec import load_experiment
from memo.networks import PolicyConfig, build_policy
from memo.ppo import PPOConfig
from memo.transfer import ZERO_SHOT, TransferConfig, load_groups, transfer

ROOT = Path(__file__).resolve().parents[2]
ROBOTS = ROOT / "robots"
EXPERIMENTS_DIR = ROOT / "experiments"
SMOKE = "scales:\n  smoke: {expert_steps: 2048, imitation_iterations: 2, transfer_steps: 3000}\n"


def _spec(tmp_path, body: str, name="targets", methods="memo, rl-mlp"):
    path = tmp_path / f"{name}.yaml"
    path.write_text(
        f"name: {name}\ntrain_robot: {ROBOTS / 'centipede-6.yaml'}\ntask: locomotion-frozen\n"
        f"methods: [{methods}]\nseeds: [0]\n{body}{SMOKE}"
    )
    return path


def _arg(args, flag):
    return args[args.index(flag) + 1]


def test_task_transfer_trains_the_train_robot_on_each_new_task(tmp_path):
    path = _spec(tmp_path, "transfer_tasks: [locomotion-ridged, locomotion-gap]\n")
    spec = load_experiment(path)
    assert [t.name for t in spec.targets()] == ["centipede-6@locomotion-ridged", "centipede-6@locomotion-gap"]
    jobs = plan(spec, "smoke", tmp_path / "runs")
    transfers = {j.name: j for j in jobs if j.robot}
    assert sorted(transfers) == [
        f"transfer/centipede-6@{task}/{m}/seed0"
        for task in ("locomotion-gap", "locomotion-ridged")
        for m in ("memo", "rl-mlp")
    ]
    for job in transfers.values():
        task = job.robot.split("@")[1]
        assert _arg(job.args, "--task") == task
        robot = _arg(job.args, "--to") if job.args[0] == "transfer" else job.args[1]
        assert Path(robot) == ROBOTS / "centipede-6.yaml"
    # pretraining is on the spec's task, whatever the targets
    expert = next(j for j in jobs if j.name == "pretrain/seed0/expert")
    assert _arg(expert.args, "--task") == "locomotion-frozen"


def test_structure_and_task_targets_together_and_pretraining_unchanged(tmp_path):
    both = load_experiment(
        _spec(
            tmp_path, f"transfer_robots: [{ROBOTS / 'centipede-8.yaml'}]\ntransfer_tasks: [locomotion-gap]\n"
        )
    )
    robots_only = load_experiment(_spec(tmp_path, f"transfer_robots: [{ROBOTS / 'centipede-8.yaml'}]\n", "r"))
    assert [t.name for t in both.targets()] == ["centipede-8", "centipede-6@locomotion-gap"]
    pre = [(j.name, j.args) for j in plan(both, "smoke", tmp_path) if not j.robot]
    assert pre == [(j.name, j.args) for j in plan(robots_only, "smoke", tmp_path) if not j.robot]


def test_a_spec_without_targets_or_with_a_repeated_target_is_an_error(tmp_path):
    with pytest.raises(RunError, match=r"targets\.yaml: transfer_robots: .*transfer_tasks"):
        load_experiment(_spec(tmp_path, ""))
    twice = f"transfer_robots: [{ROBOTS / 'centipede-8.yaml'}, {ROBOTS / 'centipede-8.yaml'}]\n"
    with pytest.raises(RunError, match=r"centipede-8.*twice.*name"):
        load_experiment(_spec(tmp_path, twice))
    with pytest.raises(RunError, match=r"transfer_tasks\.0: 'no-such-task' is neither a built-in task"):
        load_experiment(_spec(tmp_path, "transfer_tasks: [no-such-task]\n"))


def _broken(tmp_path, joints, name="broken"):
    body = (
        f"transfer_robots:\n  - {{robot: {ROBOTS / 'centipede-8.yaml'}, name: centipede-8-broken, "
        f"broken_joints: [{', '.join(joints)}]}}\n"
    )
    return _spec(tmp_path, body, name)


def test_broken_joints_are_passed_to_every_transfer_job(tmp_path):
    joints = ["seg0/left_leg/knee", "seg2/yaw"]
    spec = load_experiment(_broken(tmp_path, joints))
    transfers = [j for j in plan(spec, "smoke", tmp_path) if j.robot]
    assert {j.robot for j in transfers} == {"centipede-8-broken"} and len(transfers) == 2
    for job in transfers:
        assert _arg(job.args, "--broken-joints") == ",".join(joints)
        assert job.name.startswith("transfer/centipede-8-broken/")
    assert (
        reporting.target_title(spec, "centipede-8-broken") == "centipede-6 -> centipede-8 (2 joints broken)"
    )


def test_an_unknown_broken_joint_names_the_file_the_field_and_the_joints(tmp_path):
    path = _broken(tmp_path, ["seg0/left_leg/knee", "seg0/tail"])
    with pytest.raises(RunError) as err:
        load_experiment(path)
    msg = str(err.value)
    assert str(path) in msg and "transfer_robots.0.broken_joints" in msg and "'seg0/tail'" in msg
    assert "seg0/left_leg/hip_yaw" in msg  # the joints it could have named


def _tiny_transfer(out, zero_shot: int, env_options=None, steps=1024, resume=False):
    ppo = PPOConfig(total_steps=steps, num_envs=4, num_steps=128, minibatches=2, epochs=2)
    cfg = TransferConfig(zero_shot_episodes=zero_shot)
    torch.manual_seed(0)  # the new master's initialisation, as `memo transfer --seed 0` seeds it
    return transfer(
        ROOT / "pretrained/centipede-6",
        ROBOTS / "centipede-8.yaml",
        "locomotion-frozen",
        out,
        ppo,
        0,
        cfg,
        resume=resume,
        show_progress=False,
        env_options=env_options,
    )


def test_zero_shot_is_written_and_leaves_training_as_it_was(tmp_path):
    with_zs = _tiny_transfer(tmp_path / "a", 4)
    without = _tiny_transfer(tmp_path / "b", 0)
    result = json.loads((with_zs.path / ZERO_SHOT).read_text())
    assert result["episodes"] == 4 and result["step"] == 0 and np.isfinite(result["eval_return"])
    assert not (without.path / ZERO_SHOT).exists()
    # the evaluation draws from none of training's random streams
    assert _learning(with_zs.path) == _learning(without.path)


def test_a_resume_evaluates_the_zero_shot_again_and_replaces_a_stale_one_with_a_warning(tmp_path):
    run = _tiny_transfer(tmp_path / "r", 4, steps=512)
    path = run.path / ZERO_SHOT
    recorded = path.read_text()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the same code gives the same zero-shot: nothing said
        _tiny_transfer(tmp_path / "r", 4, steps=1024, resume=True)
    assert path.read_text() == recorded
    stale = {**json.loads(recorded), "eval_return": -1.0}  # as if begun under another memo
    path.write_text(json.dumps(stale))
    with pytest.warns(UserWarning, match=r"zero-shot return of -1.0000.*the code changed"):
        _tiny_transfer(tmp_path / "r", 4, steps=1536, resume=True)
    mended = json.loads(path.read_text())
    assert mended.pop("replaced") == stale and mended == json.loads(recorded)
    assert len(_learning(run.path)) == 1 + 1536 // 512  # training went on as before


def _learning(run: Path) -> list[list[str]]:
    """metrics.csv without its timing columns (steps_per_s, collect_s, update_s)."""
    rows = [line.split(",") for line in (run / "metrics.csv").read_text().splitlines()]
    keep = [i for i, name in enumerate(rows[0]) if not name.endswith("_s")]
    return [[row[i] for i in keep] for row in rows]


def test_whole_policy_task_transfer_starts_from_the_pretrained_master_and_modules(tmp_path):
    ppo = PPOConfig(total_steps=512, num_envs=4, num_steps=128, minibatches=2, epochs=1)
    cfg = TransferConfig(load_master=True, fine_tune=True, zero_shot_episodes=0)
    source = ROOT / "pretrained/centipede-6"
    run = transfer(source, ROBOTS / "centipede-6.yaml", "locomotion-ridged", tmp_path / "w", ppo, 0, cfg,
                   show_progress=False)  # fmt: skip
    assert run.read_config()["extra"]["load_master"] is True
    trained = torch.load(run.latest, weights_only=False)["policy"]
    src = torch.load(source / "checkpoints" / "best.pt", weights_only=False)["policy"]
    for prefix in ("master.", "modules_by_type."):  # one update away from the pretrained weights
        keys = [k for k in src if k.startswith(prefix)]
        assert keys and all(trained[k].shape == src[k].shape for k in keys)
        assert any(not torch.equal(trained[k], src[k]) for k in keys)  # fine-tuned: they moved
        assert max((trained[k] - src[k]).abs().max().item() for k in keys) < 0.05
    # a new robot has other master shapes: refused before anything is written
    with pytest.raises(RunError, match="a new robot needs a new master"):
        transfer(source, ROBOTS / "centipede-8.yaml", "locomotion-frozen", tmp_path / "n", ppo, 0, cfg,
                 show_progress=False)  # fmt: skip
    assert not (tmp_path / "n").exists()


def test_the_expert_fine_tuned_on_a_new_task_starts_from_its_actor_and_refuses_a_new_robot(tmp_path):
    from memo.train import train

    ppo = PPOConfig(total_steps=256, num_envs=2, num_steps=128, minibatches=2, epochs=1)
    expert = train(
        ROBOTS / "worm-6.yaml", "locomotion-frozen", "mlp", tmp_path / "e", ppo, show_progress=False
    )
    cfg = TransferConfig(fine_tune=True, zero_shot_episodes=2)
    run = transfer(expert.path, ROBOTS / "worm-6.yaml", "locomotion-gap", tmp_path / "t", ppo, 0, cfg,
                   show_progress=False)  # fmt: skip
    src, tuned = (torch.load(r.latest, weights_only=False)["policy"] for r in (expert, run))
    assert max((tuned[k] - src[k]).abs().max().item() for k in src if k.startswith("actor.")) < 0.05
    # what is loaded: the actor, exactly; the critic is the new policy's own
    policy = build_policy(
        PolicyConfig.from_dict(torch.load(expert.latest, weights_only=False)["policy_config"])
    )
    with torch.no_grad():
        for p in policy.parameters():
            p.add_(1.0)
    cfg_src = policy.cfg
    load_groups(policy, src, cfg_src, cfg_src, train_missing=False, freeze=False)
    for k, v in policy.state_dict().items():
        assert torch.equal(v, src[k]) == k.startswith("actor."), k
    assert np.isfinite(json.loads((run.path / ZERO_SHOT).read_text())["eval_return"])
    with pytest.raises(RunError, match="a new robot needs modules or a graph policy"):
        transfer(expert.path, ROBOTS / "worm-10.yaml", "locomotion-frozen", tmp_path / "n", ppo, 0, cfg,
                 show_progress=False)  # fmt: skip
    assert not (tmp_path / "n").exists()


def test_expert_fine_tune_is_planned_from_the_seeds_expert_on_task_targets_only(tmp_path):
    path = _spec(tmp_path, "transfer_tasks: [locomotion-gap]\n", methods="expert-fine-tune, rl-mlp")
    jobs = {j.name: j for j in plan(load_experiment(path), "smoke", tmp_path)}
    tuned = jobs["transfer/centipede-6@locomotion-gap/expert-fine-tune/seed0"]
    assert tuned.after == ("pretrain/seed0/expert",) and _arg(tuned.args, "--from").endswith(
        "pretrain/seed0/expert"
    )
    assert _transfer_flags(tuned) == {"--fine-tune"} and _arg(tuned.args, "--normalizer") == "source"
    robots = _spec(tmp_path, f"transfer_robots: [{ROBOTS / 'centipede-8.yaml'}]\n", "r", "expert-fine-tune")
    with pytest.raises(RunError, match="put the robots in a spec of their own"):
        load_experiment(robots)


def _transfer_flags(job):
    return {a for a in job.args if a in ("--load-master", "--fine-tune")}


def test_task_targets_of_locomotion_transfer_the_whole_modular_policy(tmp_path):
    methods = "memo, memo-no-noise, rl-mlp, rl-modular, nervenet"
    body = f"transfer_robots: [{ROBOTS / 'centipede-8.yaml'}]\ntransfer_tasks: [locomotion-gap]\n"
    jobs = {
        j.name: j for j in plan(load_experiment(_spec(tmp_path, body, methods=methods)), "smoke", tmp_path)
    }
    for m in ("memo", "memo-no-noise", "rl-modular"):  # the reference's --load-master --finetune-model
        gap = jobs[f"transfer/centipede-6@locomotion-gap/{m}/seed0"]
        assert (
            _transfer_flags(gap) == {"--load-master", "--fine-tune"}
            and _arg(gap.args, "--normalizer") == "fresh"
        )
        assert _transfer_flags(jobs[f"transfer/centipede-8/{m}/seed0"]) == set()  # a new robot: a new master
    graph = jobs["transfer/centipede-6@locomotion-gap/nervenet/seed0"]
    assert _transfer_flags(graph) == {"--fine-tune"} and _arg(graph.args, "--normalizer") == "source"
    assert jobs["transfer/centipede-6@locomotion-gap/rl-mlp/seed0"].args[0] == "train"  # from scratch
    # the earlier mode, as a setting
    new_master = _spec(tmp_path, body + "settings: {task_transfer: new-master}\n", "nm", methods)
    for job in plan(load_experiment(new_master), "smoke", tmp_path / "nm"):
        assert "--load-master" not in job.args


def test_a_whole_policy_task_transfer_keeps_the_pretrainings_rollouts(tmp_path):
    scale = "scales:\n  smoke: {expert_steps: 2048, imitation_iterations: 2, transfer_steps: 3000, rollout_steps: 128, transfer_rollout_steps: 32}\n"
    path = tmp_path / "r.yaml"
    path.write_text(
        f"name: r\ntrain_robot: {ROBOTS / 'centipede-6.yaml'}\ntask: locomotion-frozen\nmethods: [memo, rl-mlp]\n"
        f"seeds: [0]\ntransfer_robots: [{ROBOTS / 'centipede-8.yaml'}]\ntransfer_tasks: [locomotion-gap]\n{scale}"
    )
    for job in plan(load_experiment(path), "smoke", tmp_path):
        if job.robot:  # every method on the task target alike; the new robot gets the transfer's
            assert _arg(job.args, "--num-steps") == ("128" if "@" in job.robot else "32"), job.name


def test_grasp_task_targets_train_a_new_master_as_the_reference(tmp_path):
    spec = load_experiment(EXPERIMENTS_DIR / "claw-4-cube-to-sphere.yaml")
    jobs = [
        j
        for j in plan(spec, "smoke", tmp_path / spec.name / "smoke")
        if j.robot and j.method in ("memo", "rl-modular")
    ]
    assert jobs and all(_transfer_flags(j) == set() for j in jobs)


def test_transfer_env_options_merge_over_the_source_runs(tmp_path):
    run = _tiny_transfer(tmp_path / "c", 0, {"broken_joints": ["seg1/yaw"]})
    options = run.read_config()["env_options"]
    assert options["broken_joints"] == ["seg1/yaw"] and options["local_frame"] == "module"


def _fake_run(root, job, values, zero_shot=None):
    run = root / job.name
    run.mkdir(parents=True, exist_ok=True)
    lines = ["update,steps,eval_return"] + [f"{i + 1},{(i + 1) * 100},{v}" for i, v in enumerate(values)]
    (run / "metrics.csv").write_text("\n".join(lines) + "\n")
    (run / DONE_MARKER).write_text(json.dumps({"name": job.name, "ok": True, "commit": "abc"}))
    if zero_shot is not None:
        (run / ZERO_SHOT).write_text(json.dumps({"eval_return": zero_shot, "episodes": 8, "return": 0.0}))


def test_report_titles_task_targets_and_gives_the_zero_shot_table(tmp_path):
    spec = load_experiment(_spec(tmp_path, "transfer_tasks: [locomotion-gap]\n"))
    root = tmp_path / "runs"
    for job in (j for j in plan(spec, "smoke", root) if j.robot):
        memo = job.method == "memo"
        _fake_run(root, job, np.linspace(1, 30 if memo else 10, 30), 5.0 if memo else None)
    text = reporting.write_report(spec, "smoke", root, "cmd").read_text()
    assert "centipede-6: locomotion-frozen -> locomotion-gap" in text
    assert "Zero-shot" in text and "| memo | 5.00 +- 0.00 | 1 |" in text
    assert "| rl-mlp | " in text and "| rl-mlp | 0" not in text.split("Zero-shot")[1]
    assert "Re-evaluated on a resume" not in text
    memo_job = next(j for j in plan(spec, "smoke", root) if j.robot and j.method == "memo")
    path = root / memo_job.name / ZERO_SHOT  # as record_zero_shot leaves a stale one it replaced
    path.write_text(json.dumps({**json.loads(path.read_text()), "replaced": {"eval_return": 1.0}}))
    text = reporting.write_report(spec, "smoke", root, "cmd").read_text()
    assert "Re-evaluated on a resume (the code changed since the run began" in text
    assert f"`{memo_job.name}`" in text.split("Re-evaluated on a resume")[1]


def test_overview_has_one_row_per_pair_across_specs_and_a_figure(tmp_path):
    runs = tmp_path / "runs"
    specs = [
        load_experiment(_spec(tmp_path, "transfer_tasks: [locomotion-gap, locomotion-ridged]\n", "tasks")),
        load_experiment(_broken(tmp_path, ["seg2/yaw"], "damaged")),
        load_experiment(_spec(tmp_path, f"transfer_robots: [{ROBOTS / 'centipede-8.yaml'}]\n", "not-run")),
    ]
    for spec in specs[:2]:
        for job in (j for j in plan(spec, "smoke", runs / spec.name / "smoke") if j.robot):
            _fake_run(runs / spec.name / "smoke", job, np.linspace(1, 20 if job.method == "memo" else 10, 30))
    path = overview.write_overview(specs, "smoke", runs, tmp_path / "out", "memo experiment report ...")
    text = path.read_text()
    rows = [line for line in text.splitlines() if line.startswith("| tasks") or line.startswith("| damaged")]
    assert len(rows) == 3  # two task targets, one damaged robot
    assert any("locomotion-frozen -> locomotion-ridged" in r for r in rows)
    assert all("**" in r for r in rows)  # MeMo beats its baseline in every synthetic pair: a ratio
    assert "not-run" in text.split("No runs yet:")[1]
    assert (tmp_path / "out/overview.png").stat().st_size > 10_000
    assert (tmp_path / "out/overview.csv").read_text().count("\n") == 1 + 3 * 2


def test_overview_gives_the_ratio_to_the_best_baseline_memo_reaches_when_the_best_is_out_of_reach(tmp_path):
    runs = tmp_path / "runs"
    spec = load_experiment(
        _spec(tmp_path, "transfer_tasks: [locomotion-gap]\n", "far", "memo, rl-mlp, rl-modular")
    )
    ends = {"memo": 20, "rl-mlp": 10, "rl-modular": 40}  # rl-modular out of MeMo's reach
    for job in (j for j in plan(spec, "smoke", runs / spec.name / "smoke") if j.robot):
        _fake_run(runs / spec.name / "smoke", job, np.linspace(1, ends[job.method], 30))
    text = overview.write_overview([spec], "smoke", runs, tmp_path / "out", "cmd").read_text()
    row = next(line for line in text.splitlines() if line.startswith("| far"))
    group = reporting.read_groups(spec, "smoke", runs / spec.name / "smoke")[0]
    reached = report.ratios_by_baseline(group.curves)["rl-mlp"]
    assert group.best == "rl-modular" and group.ratio.value is None and reached.value > 1
    assert row.endswith(
        f"| rl-modular | not defined (MeMo never reached the best baseline's final return); "
        f"{reached.value:.2f}x vs rl-mlp, the best baseline MeMo reaches |"
    )


def test_overview_tells_a_method_to_come_from_one_not_in_the_spec(tmp_path):
    runs = tmp_path / "runs"
    specs = [
        load_experiment(_spec(tmp_path, "transfer_tasks: [locomotion-gap]\n", "two")),
        load_experiment(
            _spec(tmp_path, "transfer_tasks: [locomotion-gap]\n", "three", "memo, rl-mlp, rl-modular")
        ),
    ]
    for spec in specs:
        for job in (j for j in plan(spec, "smoke", runs / spec.name / "smoke") if j.robot):
            if job.method != "rl-modular":  # planned in "three", not run yet
                _fake_run(
                    runs / spec.name / "smoke", job, np.linspace(1, 20 if job.method == "memo" else 10, 30)
                )
    text = overview.write_overview(specs, "smoke", runs, tmp_path / "out", "cmd").read_text()
    header = next(line for line in text.splitlines() if line.startswith("| experiment"))
    column = header.split(" | ").index("rl-modular")
    cell = {
        line.split(" | ")[0]: line.split(" | ")[column]
        for line in text.splitlines()
        if line.startswith(("| two", "| three"))
    }
    assert cell == {"| two": "-", "| three": overview.NOT_YET}


def test_an_overview_from_published_reports_equals_the_one_from_their_runs(tmp_path):
    import shutil

    runs, published = tmp_path / "runs", tmp_path / "published"
    specs = [
        load_experiment(_spec(tmp_path, "transfer_tasks: [locomotion-gap, locomotion-ridged]\n", "tasks")),
        load_experiment(_broken(tmp_path, ["seg2/yaw"], "damaged")),
    ]
    rng = np.random.default_rng(0)
    for spec in specs:
        root = runs / spec.name / "smoke"
        for job in (j for j in plan(spec, "smoke", root) if j.robot):
            top = 20 if job.method == "memo" else 10
            _fake_run(root, job, np.linspace(1, top, 30) + rng.normal(0, 2, 30))
        reporting.write_report(spec, "smoke", root, "cmd")
        shutil.copytree(root / "report", published / spec.name)
    from_runs = overview.write_overview(specs, "smoke", runs, tmp_path / "a", "cmd").read_text()
    shutil.rmtree(runs / "damaged")  # its runs gone: only its report is left
    mixed = overview.write_overview(specs, "smoke", runs, tmp_path / "b", "cmd", [published]).read_text()

    def rows(text):
        return [line for line in text.splitlines() if line.startswith(("| tasks", "| damaged"))]

    assert len(rows(from_runs)) == 3
    assert rows(mixed) == [
        r.replace("| damaged |", f"| damaged{overview.PUBLISHED_MARK} |") for r in rows(from_runs)
    ]
    assert str(published / "damaged") in mixed and "No runs yet" not in mixed
    (published / "damaged" / "centipede-8-broken.finals.csv").write_text("method,final\nmemo,1.0\n")
    with pytest.raises(
        RunError, match=r"centipede-8-broken\.finals\.csv: expected the columns method, seeds"
    ):
        overview.write_overview(specs, "smoke", runs, tmp_path / "c", "cmd", [published])


def test_report_cli_refuses_root_with_several_specs(tmp_path):
    from typer.testing import CliRunner

    from memo.cli import app

    a, b = (
        _spec(tmp_path, "transfer_tasks: [locomotion-gap]\n", "a"),
        _spec(tmp_path, "transfer_tasks: [locomotion-gap]\n", "b"),
    )
    result = CliRunner().invoke(app, ["experiment", "report", str(a), str(b), "--root", str(tmp_path)])
    assert result.exit_code == 1 and "--runs" in result.output


# --- pretraining shared between experiments (pretraining_from) ------------------------------


def _sharing(tmp_path, extra="", name="reuser", scales=SMOKE):
    (tmp_path / "source.yaml").write_text(
        f"name: source\ntrain_robot: {ROBOTS / 'centipede-6.yaml'}\ntask: locomotion-frozen\n"
        f"transfer_robots: [{ROBOTS / 'centipede-8.yaml'}]\nmethods: [memo, rl-mlp]\nseeds: [0, 1]\n{SMOKE}"
    )
    path = tmp_path / f"{name}.yaml"
    path.write_text(
        f"name: {name}\ntrain_robot: {ROBOTS / 'centipede-6.yaml'}\ntask: locomotion-frozen\n"
        f"transfer_robots: [{ROBOTS / 'centipede-4.yaml'}]\nmethods: [memo, rl-modular]\nseeds: [0]\n"
        f"pretraining_from: source.yaml\n{extra}{scales}"
    )
    return path


def test_shared_pretraining_lives_in_the_other_experiments_root(tmp_path):
    spec = load_experiment(_sharing(tmp_path))
    runs = tmp_path / "runs"
    source = plan(load_experiment(tmp_path / "source.yaml"), "smoke", runs / "source" / "smoke")
    jobs = {j.name: j for j in plan(spec, "smoke", runs / "reuser" / "smoke")}
    home = runs / "source" / "smoke"
    for name in ("pretrain/seed0/expert", "pretrain/seed0/memo", "pretrain/seed0/rl-modular"):
        assert jobs[name].home == str(home) and jobs[name].args[-1] == str(home / name)
    # the jobs both plan are the same commands, in the same directories
    for job in source:
        if job.name in jobs:
            assert jobs[job.name].args == job.args
    memo = jobs["transfer/centipede-4/memo/seed0"]
    assert _arg(memo.args, "--from") == str(home / "pretrain/seed0/memo") and memo.home == ""
    assert memo.args[-1] == str(runs / "reuser/smoke/transfer/centipede-4/memo/seed0")


def test_shared_pretraining_must_pretrain_alike_and_needs_the_default_layout(tmp_path):
    other = "scales:\n  smoke: {expert_steps: 4096, imitation_iterations: 2, transfer_steps: 3000}\n"
    with pytest.raises(
        RunError, match=r"pretraining_from: .*source.yaml pretrains differently \(scales.smoke.expert_steps\)"
    ):
        load_experiment(_sharing(tmp_path, scales=other))
    path = _sharing(tmp_path, name="flat")
    path.write_text(path.read_text().replace("task: locomotion-frozen", "task: locomotion-flat"))
    with pytest.raises(RunError, match=r"pretrains differently \(task\)"):
        load_experiment(path)
    spec = load_experiment(_sharing(tmp_path))
    with pytest.raises(RunError, match=r"RUNS/<experiment>/<scale>"):
        plan(spec, "smoke", tmp_path / "elsewhere")


def test_a_shared_job_done_by_the_other_experiment_is_reused_not_rerun(tmp_path):
    """run_job takes the job's lock, then finds it finished (by the experiment that holds the
    pretraining) and returns its result without running its command."""
    from memo.experiments.runner import job_status, run_job

    spec = load_experiment(_sharing(tmp_path))
    root = tmp_path / "runs" / "reuser" / "smoke"
    expert = next(j for j in plan(spec, "smoke", root) if j.name == "pretrain/seed0/expert")
    assert job_status(root, expert) == "new"
    done = Path(expert.home) / expert.name
    done.mkdir(parents=True)
    marker = {"name": expert.name, "ok": True, "resumed": False, "wall_s": 9.0, "cpu_s": 9.0, "log": "l"}
    (done / DONE_MARKER).write_text(json.dumps(marker))
    assert job_status(root, expert) == "done"
    result = run_job(expert, str(root))
    assert result.ok and result.wall_s == 0.0 and not (root / "logs").exists()


def test_robustness_keeps_a_damaged_targets_broken_joints_and_draws_others():
    from memo.experiments.robustness import conditions

    joints = tuple(f"j{i}" for i in range(30))
    conds = {c.name: c.options for c in conditions(joints, 7, already=("j3", "j4"))}
    broken = conds["broken joints 10%"]["broken_joints"]
    assert broken[:2] == ["j3", "j4"] and len(broken) == 2 + 3 and len(set(broken)) == 5
    assert conds["clean"] == {}  # as trained: the run's own options, its broken joints included


def test_jobs_are_submitted_method_by_method_with_dependencies_first(tmp_path):
    from memo.experiments.runner import by_method_priority

    spec = load_experiment(EXPERIMENTS_DIR / "centipede-6-to-12.yaml")
    jobs = plan(spec, "cpu", tmp_path / spec.name / "cpu")
    ordered = by_method_priority(jobs, spec.methods)
    assert sorted(j.name for j in ordered) == sorted(j.name for j in jobs)
    seen = set()
    for job in ordered:
        assert set(job.after) <= seen, f"{job.name} before {set(job.after) - seen}"
        seen.add(job.name)
    ranks = [-1 if not j.method else spec.methods.index(j.method) for j in ordered]
    assert ranks == sorted(ranks)  # experts, then memo's jobs, then rl-mlp's, ... the ablations last


def test_methods_filter_keeps_those_methods_and_the_pretraining_they_need(tmp_path):
    from memo.experiments.plan import select_methods

    spec = load_experiment(EXPERIMENTS_DIR / "centipede-6-to-24.yaml")  # pretraining in centipede-6-to-12
    jobs = plan(spec, "cpu", tmp_path / spec.name / "cpu")
    chosen = select_methods(jobs, ["memo", "rl-mlp"])
    names = {j.name for j in chosen}
    assert {j.method for j in chosen} == {"", "memo", "rl-mlp"}  # experts: memo's imitation needs them
    assert all(set(j.after) <= names for j in chosen)
    assert [j.name for j in chosen] == [j.name for j in jobs if j.name in names]  # plan order kept
    transfers = [j for j in chosen if j.robot]
    assert len(transfers) == 2 * len(spec.seeds) and any(j.home for j in chosen)  # the shared pretraining
    assert select_methods(jobs, None) == jobs


def test_methods_filter_names_an_unknown_method():
    from memo.experiments.runner import check_methods

    spec = load_experiment(EXPERIMENTS_DIR / "centipede-6-to-24.yaml")
    with pytest.raises(RunError, match=r"--methods memo-typo: not a method of .*centipede-6-to-24.yaml"):
        check_methods([spec], ["memo", "memo-typo"])
    check_methods([spec], None)


def test_a_spec_that_cannot_be_planned_leaves_no_folder_behind(tmp_path):
    from memo.experiments.runner import run_experiment

    spec = load_experiment(EXPERIMENTS_DIR / "centipede-6-to-24.yaml")
    root = tmp_path / "elsewhere"  # pretraining_from needs RUNS/<name>/<scale>
    with pytest.raises(RunError, match="pretraining_from needs the default layout"):
        run_experiment(spec, "smoke", root)
    assert not root.exists()


def test_done_runs_made_with_other_arguments_are_not_reused(tmp_path):
    from dataclasses import replace

    from memo.experiments.runner import check_unchanged

    spec = load_experiment(_spec(tmp_path, "transfer_tasks: [locomotion-gap]\n"))
    root = tmp_path / "runs"
    jobs = plan(spec, "smoke", root)
    job = next(j for j in jobs if j.robot)
    _fake_run(root, job, [1.0, 2.0])
    marker = root / job.name / DONE_MARKER
    check_unchanged(root, jobs)  # a marker from before markers kept the command: trusted
    elsewhere = tuple(a.replace(str(root), "/moved/runs") for a in job.args)  # same job, moved
    marker.write_text(json.dumps({"name": job.name, "ok": True, "args": list(elsewhere)}))
    check_unchanged(root, jobs)
    edited = replace(job, args=(*job.args, "--lr", "0.001"))
    with pytest.raises(
        RunError, match=r"(?s)1 runs .*\(done\): the plan now adds `--lr 0.001`.*new --runs folder"
    ):
        check_unchanged(root, [edited])


def test_an_interrupted_run_is_not_resumed_under_other_arguments(tmp_path, monkeypatch):
    from dataclasses import replace

    from memo.experiments import runner

    spec = load_experiment(_spec(tmp_path, "transfer_tasks: [locomotion-gap]\n"))
    root = tmp_path / "runs"
    job = next(j for j in plan(spec, "smoke", root) if j.robot)
    monkeypatch.setattr(runner, "job_status", lambda root, job: "interrupted")  # a checkpoint, no marker
    record = runner._started_record(root, job)
    record.parent.mkdir(parents=True)
    record.write_text(json.dumps({"args": list(job.args)}))
    runner.check_unchanged(root, [job])
    edited = replace(job, args=(*job.args, "--obs-norm-update", "rollout"))
    with pytest.raises(RunError, match=r"\(interrupted\): the plan now adds `--obs-norm-update rollout`"):
        runner.check_unchanged(root, [edited])


def test_status_counts_done_interrupted_and_new_per_method(tmp_path):
    from memo.experiments.status import experiment_status, share_left, status_lines

    spec = load_experiment(_spec(tmp_path, f"transfer_robots: [{ROBOTS / 'centipede-8.yaml'}]\n"))
    root = tmp_path / "runs"
    jobs = {j.name: j for j in plan(spec, "smoke", root)}
    done = root / "pretrain/seed0/expert"
    done.mkdir(parents=True)
    (done / DONE_MARKER).write_text("{}")
    _tiny_transfer(root / "transfer/centipede-8/memo/seed0", 0)  # a checkpoint, no done marker
    by = experiment_status(spec, "smoke", root)
    assert list(by) == ["expert", "memo", "rl-mlp"]
    assert by["expert"].counts == {"done": 1, "running": 0, "interrupted": 0, "failed": 0, "new": 0}
    # the transfer begun, the imitation not
    assert by["memo"].counts == {"done": 0, "running": 0, "interrupted": 1, "failed": 0, "new": 1}
    assert by["memo"].progress == ["transfer/centipede-8/memo/seed0 at 1,024 of 3,000 steps"]
    assert by["rl-mlp"].counts["new"] == 1 and len(jobs) == 4
    assert "1 done, 0 running, 1 interrupted, 2 not started" in status_lines(spec, "smoke", root)[0]
    # what benchmarks/matrix_cost.py counts as left of a begun job and of one not begun
    assert share_left(root, jobs["transfer/centipede-8/memo/seed0"]) == pytest.approx(1 - 1024 / 3000)
    assert share_left(root, jobs["transfer/centipede-8/rl-mlp/seed0"]) == 1.0


def test_a_failed_job_is_shown_failed_with_its_error_until_a_rerun_succeeds(tmp_path, monkeypatch):
    """A job whose command exits with an error is "failed" (not "not started") in the status,
    with the log to read; its next attempt clears that, and a success leaves only the marker."""
    from memo.experiments import runner
    from memo.experiments.status import experiment_status, job_state, status_lines

    spec = load_experiment(_spec(tmp_path, f"transfer_robots: [{ROBOTS / 'centipede-8.yaml'}]\n"))
    root = tmp_path / "runs"
    job = {j.name: j for j in plan(spec, "smoke", root)}["transfer/centipede-8/memo/seed0"]
    result = runner.run_job(job, str(root))  # its source run does not exist: `memo transfer` exits 1
    assert not result.ok and result.error.startswith("exit 1; see ")
    assert json.loads(runner.failure_record(root, job).read_text())["error"] == result.error
    assert job_state(root, job) == "failed" and not (root / job.name / DONE_MARKER).exists()
    assert experiment_status(spec, "smoke", root)["memo"].progress == [f"{job.name} (failed: {result.error})"]
    assert "0 done, 0 running, 0 interrupted, 1 failed, 3 not started" in status_lines(spec, "smoke", root)[0]

    def succeed(job, args, log, resumed, threads, driver, pusher=None):
        assert not runner.failure_record(root, job).exists()  # cleared as the attempt starts
        (root / job.name).mkdir(parents=True, exist_ok=True)
        return runner.JobResult(job.name, True, resumed, 1.0, 1.0, str(log), "", "abc", tuple(job.args))

    monkeypatch.setattr(runner, "_run_command", succeed)
    assert runner.run_job(job, str(root)).ok
    assert job_state(root, job) == "done" and not runner.failure_record(root, job).exists()


def test_status_with_storage_reads_what_a_cluster_run_pushed(tmp_path):
    """`memo experiment status SPEC --storage URI` (the driver's root empty, every fact in
    storage): a done marker and its CPU time, a failed attempt with its error, an interrupted
    job at its pushed checkpoint's step, a running one by its fresh heartbeat, which goes stale
    when its node dies."""
    import time

    from typer.testing import CliRunner

    from memo.cli import app
    from memo.experiments.status import StoredRuns, experiment_status
    from memo.experiments.storage import Storage

    path = _spec(tmp_path, f"transfer_robots: [{ROBOTS / 'centipede-8.yaml'}]\n")
    spec = load_experiment(path)
    root, storage = tmp_path / "runs", Storage(tmp_path / "store")
    (tmp_path / "expert").mkdir()
    (tmp_path / "expert" / "config.yaml").write_text("seed: 0\n")
    files = storage.push("pretrain/seed0/expert", tmp_path / "expert")
    storage.mark_done("pretrain/seed0/expert", files, {"ok": True, "resumed": False, "cpu_s": 100.0})
    storage.mark_failed("pretrain/seed0/memo", {"error": "exit 1; see s3://b/logs/pretrain__seed0__memo.log"})
    transfer_job = "transfer/centipede-8/memo/seed0"
    storage.push(transfer_job, _tiny_transfer(tmp_path / "transfer", 0).path)  # its checkpoint at 1,024
    storage.beat("transfer/centipede-8/rl-mlp/seed0", every_s=30.0)
    by = experiment_status(spec, "smoke", root, StoredRuns(storage))
    assert by["expert"].counts["done"] == 1 and by["rl-mlp"].counts["running"] == 1
    assert by["memo"].counts == {"done": 0, "running": 0, "interrupted": 1, "failed": 1, "new": 0}
    assert by["memo"].progress == [
        "pretrain/seed0/memo (failed: exit 1; see s3://b/logs/pretrain__seed0__memo.log)",
        f"{transfer_job} at 1,024 of 3,000 steps",
    ]
    assert not root.exists()  # read from storage only
    result = CliRunner().invoke(
        app, ["experiment", "status", str(path), "--root", str(root), "--storage", str(tmp_path / "store")]
    )
    assert result.exit_code == 0, result.output
    assert (
        f"targets (smoke, {storage.uri}): 1 done, 1 running, 1 interrupted, 1 failed, 0 not started"
        in result.output
    )
    stale = {**storage.running("transfer/centipede-8/rl-mlp/seed0"), "time": time.time() - 3600}
    storage.put_json("runs/transfer/centipede-8/rl-mlp/seed0/running.json", stale)  # its node died
    assert experiment_status(spec, "smoke", root, StoredRuns(storage))["rl-mlp"].counts["new"] == 1


def test_a_robot_that_does_not_build_stops_the_run_before_any_job(tmp_path):
    """A typo in a transfer robot's file is found before the pretraining runs, not after it:
    the error names the spec's field, the robot file and its bad field, and no folder is made."""
    from memo.experiments.runner import run_experiment

    shutil.copy(ROBOTS / "centipede-6.yaml", tmp_path / "centipede-6.yaml")
    (tmp_path / "typo.yaml").write_text("extends: centipede-6.yaml\nname: typo\nsegmnets: 5\n")
    spec = load_experiment(_spec(tmp_path, "transfer_robots: [typo.yaml]\n"))  # loads: the file exists
    root = tmp_path / "runs"
    with pytest.raises(RunError) as err:
        run_experiment(spec, "smoke", root)
    message = str(err.value)
    assert "transfer_robots.0: 'typo.yaml' does not build" in message
    assert "segmnets: unknown key; did you mean 'segments'?" in message
    assert not root.exists()


def test_status_tells_a_job_being_run_from_an_interrupted_one_by_its_lock(tmp_path):
    from memo.experiments.runner import job_lock
    from memo.experiments.status import experiment_status, status_lines
    from memo.experiments.storage import file_lock

    spec = load_experiment(_spec(tmp_path, f"transfer_robots: [{ROBOTS / 'centipede-8.yaml'}]\n"))
    root = tmp_path / "runs"
    jobs = {j.name: j for j in plan(spec, "smoke", root)}
    transfer, expert = jobs["transfer/centipede-8/memo/seed0"], jobs["pretrain/seed0/expert"]
    imitation = jobs["pretrain/seed0/memo"]
    _tiny_transfer(root / transfer.name, 0)  # a checkpoint, no done marker
    ckpt = torch.load(root / transfer.name / "checkpoints/latest.pt", weights_only=False)
    (root / imitation.name / "checkpoints").mkdir(parents=True)  # an imitation 1 DAgger iteration in
    torch.save({**ckpt, "iteration": 1}, root / imitation.name / "checkpoints/latest.pt")
    with file_lock(job_lock(root, transfer)), file_lock(job_lock(root, expert)):  # as run_job holds it
        by = experiment_status(spec, "smoke", root)
        lines = status_lines(spec, "smoke", root)
    assert by["memo"].counts == {"done": 0, "running": 1, "interrupted": 1, "failed": 0, "new": 0}
    assert by["memo"].progress == [
        "pretrain/seed0/memo at 1 of 2 iterations",
        "transfer/centipede-8/memo/seed0 at 1,024 of 3,000 steps (running)",
    ]
    assert by["expert"].counts["running"] == 1  # started, no checkpoint yet
    assert "0 done, 2 running, 1 interrupted, 1 not started" in lines[0]
    after = experiment_status(spec, "smoke", root)  # the lock released: the process ended
    assert after["memo"].counts["interrupted"] == 2 and after["expert"].counts["new"] == 1


def test_status_estimates_the_cpu_time_left_from_finished_jobs_of_the_same_stage(tmp_path):
    from memo.experiments.status import experiment_status, status_lines

    body = f"transfer_robots: [{ROBOTS / 'centipede-8.yaml'}]\n"
    path = _spec(tmp_path, body)
    path.write_text(path.read_text().replace("seeds: [0]", "seeds: [0, 1, 2]"))
    spec = load_experiment(path)
    root = tmp_path / "runs"

    def finish(name: str, cpu_s: float, resumed: bool = False) -> None:
        (root / name).mkdir(parents=True)
        marker = {"name": name, "ok": True, "resumed": resumed, "cpu_s": cpu_s}
        (root / name / DONE_MARKER).write_text(json.dumps(marker))

    for seed in range(3):
        finish(f"pretrain/seed{seed}/expert", 100.0)
    finish("pretrain/seed0/memo", 30.0)
    finish("pretrain/seed1/memo", 50.0, resumed=True)  # its marker holds only its last part
    finish("transfer/centipede-8/memo/seed0", 3600.0)
    _tiny_transfer(root / "transfer/centipede-8/memo/seed1", 0)  # 1,024 of 3,000 steps done
    by = experiment_status(spec, "smoke", root)
    # memo: seed 2's imitation (30 s, from seed 0's: seed 1 resumed), seed 1's transfer (2/3 of
    # 3600 s: 1024 of 3000 steps done), seed 2's transfer (3600 s)
    memo = by["memo"].left
    assert memo.estimated == 3 and memo.unknown == 0
    assert memo.cpu_s == pytest.approx(30.0 + 3600.0 * (1 - 1024 / 3000) + 3600.0)
    assert by["rl-mlp"].left.estimated == 0 and by["rl-mlp"].left.unknown == 3  # nothing to go by
    head = status_lines(spec, "smoke", root, cores=2)[0]
    assert head.endswith("~1.7 core-h left for 3 jobs, 3 without an estimate (at least ~0.8 h on 2 cores)")


def test_status_estimates_a_job_without_finished_peers_from_jobs_of_its_class(tmp_path):
    """An ablation's first imitation costs what the experiment's other imitations cost per DAgger
    iteration; a transfer, what finished transfers of the same policy, robot, task and rollout
    cost per PPO update, whichever method ran them."""
    from memo.experiments.status import CostModel, experiment_status

    body = f"transfer_robots: [{ROBOTS / 'centipede-8.yaml'}]\n"
    spec = load_experiment(_spec(tmp_path, body, methods="memo, memo-no-noise, rl-modular"))
    root = tmp_path / "runs"
    jobs = {j.name: j for j in plan(spec, "smoke", root)}
    for name, cpu_s in [("pretrain/seed0/memo", 40.0), ("transfer/centipede-8/memo/seed0", 600.0)]:
        (root / name).mkdir(parents=True)
        (root / name / DONE_MARKER).write_text(json.dumps({"ok": True, "resumed": False, "cpu_s": cpu_s}))
    costs = CostModel()
    for job in jobs.values():
        costs.learn(root, job)
    imitation, transfer = jobs["pretrain/seed0/memo-no-noise"], jobs["transfer/centipede-8/rl-modular/seed0"]
    assert costs.cpu_s(root, imitation) == pytest.approx(40.0)  # 2 iterations at 20 s
    assert costs.cpu_s(root, transfer) == pytest.approx(600.0)  # 2 updates at 300 s: 3000 steps of 8 x 256
    assert costs.cpu_s(root, jobs["pretrain/seed0/rl-modular"]) is None  # centipede-6: no PPO job finished
    by = experiment_status(spec, "smoke", root)
    assert (by["memo-no-noise"].left.estimated, by["memo-no-noise"].left.unknown) == (2, 0)
    assert by["memo-no-noise"].left.cpu_s == pytest.approx(40.0 + 600.0)
    assert (by["rl-modular"].left.estimated, by["rl-modular"].left.unknown) == (1, 1)


def test_status_prices_jobs_without_finished_peers_from_measured_updates(tmp_path):
    """With a file of measured updates, a PPO job of a class no finished job ran costs its
    updates x its measured update x what finished jobs of its policy kind took against their
    own measured estimate; an imitation without peers in its experiment, what imitations took
    per DAgger iteration anywhere; a class the file lacks stays without an estimate."""
    from typer.testing import CliRunner

    from memo.cli import app
    from memo.experiments.status import CostModel, measured_key, ppo_class, read_measured

    body = f"transfer_robots: [{ROBOTS / 'centipede-8.yaml'}]\n"
    spec = load_experiment(_spec(tmp_path, body, methods="memo, rl-mlp"))
    root = tmp_path / "runs"
    jobs = {j.name: j for j in plan(spec, "smoke", root)}
    expert, rl_mlp = jobs["pretrain/seed0/expert"], jobs["transfer/centipede-8/rl-mlp/seed0"]
    imitation, transfer = jobs["pretrain/seed0/memo"], jobs["transfer/centipede-8/memo/seed0"]
    (root / expert.name).mkdir(parents=True)  # its updates measured at 2 s each; it took 6 s
    (root / expert.name / DONE_MARKER).write_text(json.dumps({"ok": True, "resumed": False, "cpu_s": 6.0}))
    measured = {measured_key(ppo_class(expert)): 2.0, measured_key(ppo_class(rl_mlp)): 5.0}
    (tmp_path / "measured.json").write_text(json.dumps(measured))
    assert read_measured(tmp_path / "measured.json") == measured
    costs = CostModel(measured)
    costs.learn(root, expert)
    updates = {name: -(-int(j.arg("--steps")) // (int(j.arg("--num-envs")) * int(j.arg("--num-steps"))))
               for name, j in jobs.items() if j.arg("--steps")}  # fmt: skip
    ratio = 6.0 / (updates[expert.name] * 2.0)  # the MLP's calibration: recorded / measured
    assert costs.cpu_s(root, rl_mlp) == pytest.approx(updates[rl_mlp.name] * 5.0 * ratio)
    assert costs.cpu_s(root, transfer) is None  # a modular transfer's class is not in the file
    assert costs.cpu_s(root, imitation) is None and CostModel().cpu_s(root, rl_mlp) is None
    other = tmp_path / "other"  # another experiment's finished imitation: 2 iterations at 15 s
    (other / "pretrain/seed0/memo").mkdir(parents=True)
    (other / "pretrain/seed0/memo" / DONE_MARKER).write_text(json.dumps({"ok": True, "cpu_s": 30.0}))
    costs.learn(other, {j.name: j for j in plan(spec, "smoke", other)}["pretrain/seed0/memo"])
    assert costs.cpu_s(root, imitation) == pytest.approx(30.0)
    (tmp_path / "bad.json").write_text("[1, 2]")
    args = ["experiment", "status", str(spec.source), "--root", str(root), "--scale", "smoke"]
    result = CliRunner().invoke(app, [*args, "--measured", str(tmp_path / "bad.json")])
    assert result.exit_code != 0 and "not a file of measured updates" in result.output
    assert "; 3 jobs without an estimate" in CliRunner().invoke(app, args).output
    result = CliRunner().invoke(app, [*args, "--measured", str(tmp_path / "measured.json")])
    assert result.exit_code == 0 and "left for 1 job, 2 without an estimate" in result.output, result.output


def test_fields_the_loader_sets_are_refused_in_the_file(tmp_path):
    path = _spec(tmp_path, "transfer_tasks: [locomotion-gap]\npretraining_experiment: elsewhere\n")
    with pytest.raises(RunError, match=r"pretraining_experiment: set by the loader"):
        load_experiment(path)
