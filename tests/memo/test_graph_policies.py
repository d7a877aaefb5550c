"""The baselines that read the body graph (docs/BASELINES.md): NerveNet-Conv (and NerveNet with
its GRU update, "nervenet-gru" here) and the MetaMorph-style transformer. Each runs forward and
backward on every shipped robot, equals itself after save/load, round-trips its config, trains
by PPO through `memo train`, and its transfer loads every node type the two robots share (the
rest, and the critic, start fresh)."""

import io
import json
from pathlib import Path

import numpy as np
import pytest
import torch
from typer.testing import CliRunner

import morphogen
from memo.cli import app
from memo.errors import RunError
from memo.experiments.plan import plan
from memo.experiments.spec import ExperimentSpec
from memo.networks import GRAPH_KINDS, PolicyConfig, body_graph, build_policy, load_policy
from memo.runs import RunDir
from memo.transfer import load_groups
from morphogen.envs.structure import ObservationStructure

ROOT = Path(__file__).resolve().parents[2]
ROBOTS = sorted((ROOT / "robots").glob("*.yaml"))
TINY_SIZES = {
    "nervenet": {"hidden": 16, "steps": 2},
    "nervenet-gru": {"hidden": 16, "steps": 2, "update": "gru"},
    "metamorph": {"dim": 16, "layers": 1, "feedforward": 32},
}
VARIANTS = tuple(TINY_SIZES)  # the policy kind, or "nervenet-gru": the kind nervenet, the GRU update
TINY = ["--num-envs", "2", "--num-steps", "32", "--minibatches", "2", "--epochs", "1", "--quiet"]
_BUILT: dict = {}
JACOBIAN_ROBOTS = ("centipede-4", "claw-thumb", "hexapod", "worm-6")  # one of each body plan


def _cfg(variant: str, path, sizes: dict | None = None) -> PolicyConfig:
    if path not in _BUILT:
        _BUILT[path] = morphogen.build_file(path)
    robot = _BUILT[path]
    s = ObservationStructure.from_partition(robot.partition, 7, 14)
    kind = variant.removesuffix("-gru")
    extra = {"graph": body_graph(robot.partition, robot.model), kind: sizes or TINY_SIZES[variant]}
    return PolicyConfig(
        kind=kind, obs_dim=s.size, act_dim=s.n_joints, partition=robot.partition, structure=s, extra=extra
    )


def test_body_graph_follows_the_mjcf_tree():
    robot = morphogen.build_file(ROOT / "robots/centipede-6.yaml")
    g, part = body_graph(robot.partition, robot.model), robot.partition
    joints = part.joints
    parent_name = {
        j: (joints[p] if p >= 0 else "root") for j, p in zip(joints, g["joint_parent"], strict=True)
    }
    assert parent_name["seg0/left_leg/hip_yaw"] == "root"  # on the root segment
    assert parent_name["seg0/left_leg/hip_pitch"] == "seg0/left_leg/hip_yaw"  # same body, earlier
    assert parent_name["seg0/left_leg/knee"] == "seg0/left_leg/hip_pitch"  # the shin under the thigh
    assert parent_name["seg1/yaw"] == "root"
    assert parent_name["seg1/left_leg/hip_yaw"] == "seg1/pitch"
    names = [m.name for m in part.modules]
    module_parent = {
        n: (names[p] if p >= 0 else "root") for n, p in zip(names, g["module_parent"], strict=True)
    }
    assert module_parent["seg1/left_leg"] == "seg1" and module_parent["seg2"] == "seg1"


@pytest.mark.parametrize("kind", VARIANTS)
def test_forward_backward_and_save_load_on_every_robot(kind):
    for path in ROBOTS:
        cfg = PolicyConfig.from_dict(json.loads(json.dumps(_cfg(kind, path).to_dict())))  # round trip
        assert cfg.to_dict() == _cfg(kind, path).to_dict()
        torch.manual_seed(0)
        policy = build_policy(cfg)
        obs = torch.randn(5, cfg.obs_dim)
        mean, value = policy.action_mean(obs), policy.value(obs)
        assert mean.shape == (5, cfg.act_dim) and value.shape == (5,)
        (mean.square().sum() + value.sum() + policy.log_std.sum()).backward()
        no_grad = [k for k, p in policy.named_parameters() if p.grad is None]
        assert no_grad == [], (path.name, no_grad)
        if path.stem not in JACOBIAN_ROBOTS:
            continue
        # each joint's mean depends on its own local observation
        x = obs[:1].clone().requires_grad_(True)
        jac = torch.autograd.functional.jacobian(lambda o, p=policy: p.action_mean(o)[0], x)[:, 0]  # [J, obs]
        for j in range(cfg.act_dim):
            assert jac[j, cfg.structure.joint_slice(j)].abs().sum() > 0, (path.name, j)
    for path in ROBOTS:  # save / load
        cfg = _cfg(kind, path)
        torch.manual_seed(0)
        policy = build_policy(cfg)
        obs = torch.randn(5, cfg.obs_dim)
        buf = io.BytesIO()
        torch.save({"cfg": cfg.to_dict(), "policy": policy.state_dict()}, buf)
        buf.seek(0)
        saved = torch.load(buf, weights_only=False)
        torch.manual_seed(1)
        again = build_policy(PolicyConfig.from_dict(saved["cfg"]))
        again.load_state_dict(saved["policy"])
        with torch.no_grad():
            assert torch.equal(again.action_mean(obs), policy.action_mean(obs))
            assert torch.equal(again.value(obs), policy.value(obs))
            out = torch.empty(5, cfg.act_dim)
            policy.rollout_actor(5)(obs, out)
            torch.testing.assert_close(out, policy.action_mean(obs))


def _hops(parent: list[int]) -> np.ndarray:
    """Graph distances between the nodes (0 = the root, 1 + j = joint j) of the body graph."""
    n = len(parent) + 1
    near: list[list[int]] = [[] for _ in range(n)]
    for j, p in enumerate(parent):
        near[j + 1].append(p + 1)
        near[p + 1].append(j + 1)
    dist = np.full((n, n), n)
    for a in range(n):
        dist[a, a], queue = 0, [a]
        for b in queue:  # breadth first: the queue grows as it is read
            for c in near[b]:
                if dist[a, c] == n:
                    dist[a, c] = dist[a, b] + 1
                    queue.append(c)
    return dist


@pytest.mark.parametrize("variant", ["nervenet", "nervenet-gru"])
def test_nervenet_propagates_along_the_body_graph_only(variant):
    """After T steps a joint's action reads exactly the nodes at most T edges away: the
    messages travel the body graph's edges, one per step, in both directions."""
    cfg = _cfg(variant, ROOT / "robots/centipede-4.yaml")
    steps, s = TINY_SIZES[variant]["steps"], cfg.structure
    torch.manual_seed(0)
    policy = build_policy(cfg)
    dist = _hops(cfg.extra["graph"]["joint_parent"])
    jac = torch.autograd.functional.jacobian(lambda o: policy.action_mean(o)[0], torch.randn(1, cfg.obs_dim))[
        :, 0
    ]
    for j in range(cfg.act_dim):
        reads = [jac[j, s.global_slice].abs().sum() > 0] + [
            jac[j, s.joint_slice(k)].abs().sum() > 0 for k in range(cfg.act_dim)
        ]
        assert [bool(r) for r in reads] == list(dist[1 + j] <= steps), j


def test_nervenet_update_rules_and_old_configs():
    """conv (the default): T convolutions, each its own weights; gru: one message pair and GRU.
    A config written before the conv update (format 2) was a GRU one, and loads as one."""
    path = ROOT / "robots/centipede-4.yaml"
    conv = build_policy(_cfg("nervenet", path))
    assert len(conv.propagation) == 2 and not hasattr(conv, "update")
    assert not torch.equal(conv.propagation[0].linear.weight, conv.propagation[1].linear.weight)
    assert conv.transfer_groups()[1] == {"propagation": ("propagation.",)}
    gru = build_policy(_cfg("nervenet-gru", path))
    assert isinstance(gru.update, torch.nn.GRUCell) and not hasattr(gru, "propagation")
    old = {**_cfg("nervenet", path).to_dict(), "format": 2}
    old["extra"] = {k: v for k, v in old["extra"].items() if k != "nervenet"}
    assert PolicyConfig.from_dict(old).extra["nervenet"] == {"update": "gru"}
    build_policy(PolicyConfig.from_dict(old)).load_state_dict(
        build_policy(_cfg("nervenet", path, {"update": "gru"})).state_dict()
    )
    with pytest.raises(ValueError, match="update"):
        build_policy(_cfg("nervenet", path, {"update": "lstm"}))


@pytest.mark.parametrize("kind", VARIANTS)
def test_transfer_loads_every_shared_node_type(kind):
    src_cfg, dst_cfg = (
        _cfg(kind, ROOT / "robots/centipede-6.yaml"),
        _cfg(kind, ROOT / "robots/centipede-12.yaml"),
    )
    torch.manual_seed(0)
    src = build_policy(src_cfg)
    torch.manual_seed(1)
    dst = build_policy(dst_cfg)
    before = {k: v.clone() for k, v in dst.state_dict().items()}
    src_state = src.state_dict()
    load, missing, partial = load_groups(dst, src_state, src_cfg, dst_cfg, train_missing=False, freeze=True)
    typed, shared = dst.transfer_groups()
    assert sorted(load) == sorted(typed) and missing == []  # the graph just grows: every type shared
    if kind.startswith("nervenet"):
        assert sorted(load) == [
            "leg/hip_pitch",
            "leg/hip_yaw",
            "leg/knee",
            "root",
            "segment/pitch",
            "segment/yaw",
        ]
    else:
        assert sorted(load) == ["leg", "root", "segment"] and partial == [f"pos_embed[:{1 + 8}]"]
    after = dst.state_dict()
    loaded = [k for k in after if not k.startswith(("critic.", "log_std", "pos_embed"))]
    for k in loaded:
        assert torch.equal(after[k], src_state[k]), k
    random_init = [k for k in loaded if before[k].unique().numel() > 1]  # not the zero biases, unit norms
    assert random_init and all(not torch.equal(after[k], before[k]) for k in random_init)  # really copied
    for k in after:
        if k.startswith(("critic.", "log_std")):
            assert torch.equal(after[k], before[k]), k  # fresh
    if kind == "metamorph":
        n = src_state["pos_embed"].shape[0]
        assert torch.equal(after["pos_embed"][:n], src_state["pos_embed"])
        assert torch.equal(after["pos_embed"][n:], before["pos_embed"][n:])
    frozen = {k for k, p in dst.named_parameters() if not p.requires_grad}
    assert frozen == set(loaded) & {k for k, _ in dst.named_parameters()}


@pytest.mark.parametrize("kind", VARIANTS)
def test_transfer_to_a_new_type_needs_train_missing(kind):
    src_cfg, dst_cfg = _cfg(kind, ROOT / "robots/quadruped.yaml"), _cfg(kind, ROOT / "robots/hexapod.yaml")
    src, dst = build_policy(src_cfg), build_policy(dst_cfg)
    with pytest.raises(RunError, match="front_leg"):
        load_groups(dst, src.state_dict(), src_cfg, dst_cfg, train_missing=False, freeze=False)
    load, missing, _ = load_groups(dst, src.state_dict(), src_cfg, dst_cfg, train_missing=True, freeze=False)
    assert all(t.startswith("front_leg") for t in missing) and missing
    assert all(not t.startswith("front_leg") for t in load)
    # other sizes: refused by name (memo transfer builds the new policy at the source's sizes)
    narrower = _cfg(kind, ROOT / "robots/centipede-12.yaml", {**TINY_SIZES[kind], "hidden": 8, "dim": 8})
    c6 = _cfg(kind, ROOT / "robots/centipede-6.yaml")
    with pytest.raises(RunError, match="shape"):
        load_groups(build_policy(narrower), build_policy(c6).state_dict(), c6, narrower, False, False)


def _cli(*args):
    r = CliRunner().invoke(app, [str(a) for a in args])
    assert r.exit_code == 0, r.output
    return r


@pytest.mark.parametrize("variant", VARIANTS)
def test_ppo_trains_and_transfers_through_memo(variant, tmp_path):
    """memo train --policy KIND on centipede-4, then memo transfer --fine-tune --normalizer source
    to centipede-6: the fine-tuned policy reads the observations through the source's statistics,
    which keep updating from there. A GRU NerveNet stays one through its transfer."""
    kind, src = variant.removesuffix("-gru"), tmp_path / "src"
    update = ["--nervenet-update", "gru"] if variant.endswith("-gru") else []
    _cli(
        "train",
        ROOT / "robots/centipede-4.yaml",
        "--policy",
        kind,
        *update,
        "--steps",
        128,
        "--out",
        src,
        *TINY,
    )
    rows = (src / "metrics.csv").read_text().splitlines()
    assert len(rows) == 3  # header + 2 updates
    policy, ckpt = load_policy(src / "checkpoints/latest.pt")
    assert policy.cfg.kind == kind and type(policy).__name__ == type(build_policy(policy.cfg)).__name__
    obs = torch.randn(3, policy.cfg.obs_dim)
    again, _ = load_policy(src / "checkpoints/latest.pt")
    with torch.no_grad():
        assert torch.equal(policy.action_mean(obs), again.action_mean(obs))
    dst = tmp_path / "dst"
    _cli(
        "transfer",
        "--from",
        src,
        "--to",
        ROOT / "robots/centipede-6.yaml",
        "--steps",
        64,
        "--out",
        dst,
        "--fine-tune",
        "--normalizer",
        "source",
        *TINY,
    )
    extra = RunDir.existing(dst).read_config()["extra"]
    transferred, _ = load_policy(dst / "checkpoints/latest.pt")
    src_norm = torch.load(src / "checkpoints/latest.pt", weights_only=False)["normalizer"]
    dst_norm = torch.load(dst / "checkpoints/latest.pt", weights_only=False)["normalizer"]
    src_cols, dst_cols = policy.cfg.structure.global_columns, transferred.cfg.structure.global_columns
    samples = 2 + 2 * 32  # the transfer's: 2 envs' first observations, then TINY's one 2 x 32 rollout
    assert dst_norm["count"][dst_cols] == pytest.approx(src_norm["count"][src_cols] + samples)
    assert dst_norm["update_mask"].all()
    assert transferred.cfg.kind == kind and sorted(extra["loaded_types"]) == sorted(
        transferred.transfer_groups()[0]
    )
    assert extra["trained_types"] == []
    if kind == "nervenet":
        assert transferred.update_rule == policy.update_rule == ("gru" if update else "conv")


def test_nervenet_update_is_a_nervenet_flag(tmp_path):
    r = CliRunner().invoke(
        app,
        [
            "train",
            str(ROOT / "robots/centipede-4.yaml"),
            "--policy",
            "modular",
            "--nervenet-update",
            "gru",
            "--steps",
            "64",
            "--out",
            str(tmp_path / "run"),
            *TINY,
        ],
    )
    assert r.exit_code != 0 and "--nervenet-update is for --policy nervenet" in r.output
    assert not (tmp_path / "run").exists()


def _centipede_spec(methods: list[str], settings: dict | None = None) -> ExperimentSpec:
    """centipede-6 -> centipede-12 with `methods`, one seed, a tiny smoke scale."""
    return ExperimentSpec.model_validate(
        {
            "name": "t",
            "train_robot": str(ROOT / "robots/centipede-6.yaml"),
            "transfer_robots": [str(ROOT / "robots/centipede-12.yaml")],
            "task": "locomotion-frozen",
            "methods": methods,
            "seeds": [0],
            "scales": {"smoke": {"expert_steps": 64, "imitation_iterations": 1, "transfer_steps": 64}},
            "settings": settings or {},
        }
    )


def test_spec_methods_plan_ppo_pretraining_and_fine_tuned_transfer(tmp_path):
    spec = _centipede_spec(["nervenet", "metamorph"])
    jobs = {j.name: j for j in plan(spec, "smoke", tmp_path)}
    for kind in GRAPH_KINDS:
        pre = jobs[f"pretrain/seed0/{kind}"]
        assert pre.args[0] == "train" and pre.args[pre.args.index("--policy") + 1] == kind
        tr = jobs[f"transfer/centipede-12/{kind}/seed0"]
        assert tr.args[0] == "transfer" and "--fine-tune" in tr.args and tr.after == (pre.name,)
        assert tr.args[tr.args.index("--normalizer") + 1] == "source"  # the pretrained policy's inputs


def test_a_spec_can_fine_tune_the_graph_baselines_from_fresh_statistics(tmp_path):
    def normalizers(settings: dict) -> dict[str, str]:
        spec = _centipede_spec(["memo", "nervenet"], settings)
        jobs = [j for j in plan(spec, "smoke", tmp_path) if j.args[0] == "transfer"]
        return {j.method: j.args[j.args.index("--normalizer") + 1] for j in jobs}

    assert normalizers({}) == {"memo": "fresh", "nervenet": "source"}
    assert normalizers({"graph_transfer_normalizer": "fresh"}) == {"memo": "fresh", "nervenet": "fresh"}
    assert normalizers({"transfer_normalizer": "pooled"}) == {"memo": "pooled", "nervenet": "source"}
    assert normalizers({"transfer_normalizer": "source"}) == {"memo": "source", "nervenet": "source"}
    with pytest.raises(ValueError, match="graph_transfer_normalizer"):
        normalizers({"graph_transfer_normalizer": "pooled"})
