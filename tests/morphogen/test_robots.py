"""Every shipped robot: builds, compiles, simulates cleanly, partitions correctly, is deterministic."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from _robots_common import ROOT, assert_invariants, built, every_robot

from morphogen import build, load_robot
from morphogen.build import build_scene
from morphogen.build.check import simulate


@every_robot
def test_invariants(path):
    robot = built(path)
    assert_invariants(robot)


@every_robot
def test_simulates_2s_random_control_without_warning_or_nan(path):
    robot = built(path)
    model, data = simulate(robot, 2.0, np.random.default_rng(0))
    assert [int(w.number) for w in data.warning] == [0] * len(data.warning)
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))
    assert data.time == pytest.approx(2.0, abs=model.opt.timestep)


@every_robot
def test_home_key_rests_inside_joint_limits(path):
    robot = built(path)
    model = build_scene(robot)
    qpos = model.key("home").qpos
    for j in range(model.njnt):
        if model.jnt_limited[j]:
            lo, hi = model.jnt_range[j]
            assert lo <= qpos[model.jnt_qposadr[j]] <= hi


@every_robot
def test_same_spec_gives_byte_identical_xml(path):
    spec = load_robot(path)
    assert build(spec).xml == build(spec).xml
    assert build(spec).partition.to_json() == build(load_robot(path)).partition.to_json()


@every_robot
def test_xml_reloads_to_same_model(path):
    robot = built(path)
    again = mujoco.MjModel.from_xml_string(robot.xml)
    for size in ("nq", "nv", "nu", "nbody", "ngeom", "nkey"):
        assert getattr(again, size) == getattr(robot.model, size)
    assert again.body_mass.sum() == pytest.approx(robot.model.body_mass.sum())


@every_robot
def test_names_are_namespaced_by_module(path):
    robot = built(path)
    for module in robot.partition.modules:
        assert all(j.startswith(module.name + "/") for j in module.joints)


@every_robot
def test_partition_json_round_trips(path):
    robot = built(path)
    from morphogen.partition import Partition

    assert Partition.from_dict(robot.partition.to_dict()) == robot.partition


def test_modules_record_their_kind():
    kinds = {m.name: m.kind for m in built(ROOT / "robots/hybrid-6.yaml").partition.modules}
    assert kinds["seg1"] == "segment" and kinds["seg5/left_leg"] == "leg"
    claw = built(ROOT / "robots/claw-4.yaml").partition
    assert [m.kind for m in claw.modules] == ["arm"] + ["finger"] * 4
    assert [m["kind"] for m in claw.to_dict()["modules"]] == ["arm"] + ["finger"] * 4


@pytest.mark.parametrize("name", ["claw-3", "claw-4", "claw-5"])
def test_shipped_claws_have_position_servos(name):
    """The grasp tasks' relative actions need them: ctrl is a target within the joint's range."""
    from morphogen.envs.options import position_servos

    model = built(ROOT / f"robots/{name}.yaml").model
    assert position_servos(model, np.arange(model.nu)).all()
    np.testing.assert_array_equal(model.actuator_ctrlrange, model.jnt_range[model.actuator_trnid[:, 0]])
    kp = {model.actuator(a).name.split("/")[-1]: model.actuator_gainprm[a, 0] for a in range(model.nu)}
    assert kp == {"lift": 330.0, "base": 25.0, "tip": 17.0}


def test_partition_without_kinds_still_loads():
    """Partitions written before kinds (tests/fixtures/format1-claw-4: pretrained/claw-4's until
    2026-12-15) load with kind ""."""
    from morphogen.partition import Partition

    old = Partition.load(ROOT / "tests/fixtures/format1-claw-4/partition.json")
    assert [m.kind for m in old.modules] == [""] * 5
    assert [m.type for m in old.modules] == ["arm"] + ["finger"] * 4


@pytest.mark.parametrize(("name", "layout"), [("centipede-4", "dense"), ("centipede-12", "sparse")])
def test_jacobian_layout_follows_the_size_unless_the_spec_sets_it(name, layout):
    from morphogen.spec.robots import SPARSE_FROM_DOFS

    codes = {"dense": mujoco.mjtJacobian.mjJAC_DENSE, "sparse": mujoco.mjtJacobian.mjJAC_SPARSE}
    robot = build(load_robot(f"robots/{name}.yaml"))
    assert (robot.model.nv >= SPARSE_FROM_DOFS) == (layout == "sparse")
    assert robot.model.opt.jacobian == codes[layout]
    assert mujoco.MjModel.from_xml_string(robot.mjspec.to_xml()).opt.jacobian == codes[layout]
    other = "dense" if layout == "sparse" else "sparse"
    physics = robot.spec.physics.model_copy(update={"jacobian": other})
    forced = build(robot.spec.model_copy(update={"physics": physics}))
    assert forced.model.opt.jacobian == codes[other]
    assert build_scene(forced).opt.jacobian == codes[other]
