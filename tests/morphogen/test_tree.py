"""Module trees (`kind: tree`): the shipped tree robots, repeat and mirror, the checks that name
the field, and the four families, now built as trees, building what the old assembly built."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
import yaml
from _robots_common import ROBOT_FILES, ROOT, built

from morphogen import build, build_file, load_robot, make_env
from morphogen.build import modules as mods
from morphogen.build.context import BuildContext
from morphogen.build.presets import family_tree
from morphogen.build.tree import field_of_instance
from morphogen.errors import SpecError
from morphogen.output import resolved_spec_yaml
from morphogen.partition import Partition
from morphogen.spec.robots import MAX_ROBOT_JOINTS, SPARSE_FROM_DOFS, TreeSpec
from morphogen.spec.tree import expand

ROBOTS = ROOT / "robots"
FAMILY_FILES = [p for p in ROBOT_FILES if load_robot(p).kind != "tree"]


def _tree(tmp_path, body: str, name: str = "t.yaml"):
    path = tmp_path / name
    path.write_text("name: t\nkind: tree\n" + body)
    return path


def _refused(path) -> list[tuple[str, str]]:
    with pytest.raises(SpecError) as caught:
        build_file(path)
    for problem in caught.value.problems:
        assert problem.file == str(path)
    return [(p.field, p.message) for p in caught.value.problems]


# --- the shipped tree robots -------------------------------------------------------------------


def _types(robot) -> dict[str, str]:
    return {m.name: m.type for m in robot.partition.modules}


def test_quadruped_has_four_legs_of_one_type():
    robot = built(ROBOTS / "quadruped.yaml")
    legs = ["front_left_leg", "front_right_leg", "back_left_leg", "back_right_leg"]
    assert _types(robot) == dict.fromkeys(legs, "leg")
    assert robot.partition.root_body == "torso" and not robot.is_claw
    assert [m.kind for m in robot.partition.modules] == ["leg"] * 4


def test_hexapod_front_legs_are_their_own_type():
    robot = built(ROBOTS / "hexapod.yaml")
    assert _types(robot) == {
        "front_left_leg": "front_leg",
        "front_right_leg": "front_leg",
        "left_leg": "leg",
        "right_leg": "leg",
        "back_left_leg": "leg",
        "back_right_leg": "leg",
    }
    model = robot.model
    front = model.geom("front_left_leg/thigh").size[1] * 2  # capsule half-length
    assert front > model.geom("left_leg/thigh").size[1] * 2  # longer links


def test_claw_thumb_has_fingers_and_an_opposed_thumb():
    robot = built(ROBOTS / "claw-thumb.yaml")
    assert _types(robot) == {
        "arm": "arm",
        **{f"finger{i}": "finger" for i in range(4)},
        "thumb": "thumb",
    }
    assert robot.is_claw and robot.partition.root_body == "palm"
    assert [m.kind for m in robot.partition.modules] == ["arm"] + ["finger"] * 5
    model = robot.model
    bases = {m.name: model.body(m.bodies[0]).pos for m in robot.partition.modules[1:]}
    angles = {name: math.degrees(math.atan2(p[1], p[0])) for name, p in bases.items()}
    assert [round(angles[f"finger{i}"]) for i in range(4)] == [-45, -15, 15, 45]
    assert abs(round(angles["thumb"])) == 180  # opposite the fingers


@pytest.mark.parametrize("name", ["quadruped", "hexapod"])
def test_walkers_step_the_locomotion_env(name):
    env = make_env(built(ROBOTS / f"{name}.yaml"), "locomotion-frozen", num_envs=2, seed=0)
    obs = env.reset()
    rng = np.random.default_rng(0)
    for _ in range(5):
        obs, reward, *_ = env.step(rng.uniform(-1, 1, (2, env.act_dim)))
    assert obs.shape == (2, env.obs_dim) and np.isfinite(obs).all() and np.isfinite(reward).all()


def test_claw_thumb_steps_the_grasp_env_with_five_fingertips():
    env = make_env(built(ROBOTS / "claw-thumb.yaml"), "grasp-cube", num_envs=2, seed=0)
    assert len(env.task.tip_geoms) == 5  # the thumb is a finger kind too
    obs = env.reset()
    for _ in range(5):
        obs, reward, *_ = env.step(np.zeros((2, env.act_dim)))
    assert np.isfinite(obs).all() and np.isfinite(reward).all()


@pytest.mark.parametrize("name", ["quadruped", "hexapod", "claw-thumb"])
def test_resolved_spec_yaml_builds_the_same_robot(name, tmp_path):
    robot = built(ROBOTS / f"{name}.yaml")
    (tmp_path / "spec.yaml").write_text(resolved_spec_yaml(robot))
    again = build_file(tmp_path / "spec.yaml")
    assert again.xml == robot.xml and again.partition == robot.partition


def test_a_tree_extends_another(tmp_path):
    (tmp_path / "quadruped.yaml").write_text((ROBOTS / "quadruped.yaml").read_text())
    path = tmp_path / "long.yaml"
    path.write_text("extends: quadruped.yaml\nname: long\nroot: {length: 0.6}\n")
    robot = build_file(path)
    assert robot.model.body("front_left_leg/thigh").pos[0] == pytest.approx(0.3)
    assert _types(robot) == _types(built(ROBOTS / "quadruped.yaml"))


# --- repeat and mirror -------------------------------------------------------------------------

CHAIN = """\
root: {name: head_seg, use: segment}
modules:
  - {name: nose, use: head, attach: head_seg.front}
  - {name: tail, use: segment, attach: head_seg.back, repeat: {count: 3, first: 1}}
  - {name: left_leg, use: leg, attach: tail.left, mirror: true}
  - {name: end, use: segment, attach: tail3.back, joints: []}
"""


def test_repeat_with_mirroring_makes_left_right_pairs_with_mirrored_positions(tmp_path):
    robot = build_file(_tree(tmp_path, CHAIN))
    names = [m.name for m in robot.partition.modules]
    assert names == [
        part for k in (1, 2, 3) for part in (f"tail{k}", f"tail{k}/left_leg", f"tail{k}/right_leg")
    ]
    model = robot.model
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    root = data.xpos[model.body("head_seg").id]
    xs = [data.xpos[model.body(f"tail{k}").id][0] for k in (1, 2, 3)]
    assert xs[0] < root[0] and xs[1] < xs[0] and xs[2] < xs[1]  # a chain backwards along -x
    assert model.body("end").parentid == model.body("tail3").id  # attached to one instance
    for k in (1, 2, 3):
        for link in ("thigh", "shin"):
            left = data.xpos[model.body(f"tail{k}/left_leg/{link}").id] - root
            right = data.xpos[model.body(f"tail{k}/right_leg/{link}").id] - root
            np.testing.assert_allclose(right, left * [1, -1, 1], atol=1e-12)
            assert left[1] > 0
        left_axis = model.jnt_axis[model.joint(f"tail{k}/left_leg/hip_pitch").id]
        right_axis = model.jnt_axis[model.joint(f"tail{k}/right_leg/hip_pitch").id]
        np.testing.assert_allclose(right_axis, left_axis * [-1, 1, -1])  # a pseudo-vector's mirror
    assert "head_seg/nose" in [model.geom(g).name for g in range(model.ngeom)]


def test_mirror_from_a_right_site_and_ring_repeat(tmp_path):
    robot = build_file(
        _tree(
            tmp_path,
            "root: {name: base, use: arm}\nmodules:\n"
            "  - {name: f, use: finger, attach: base.rim, repeat: {count: 3, first: 1}}\n",
        )
    )
    assert [m.name for m in robot.partition.modules] == ["base", "f1", "f2", "f3"]
    model = robot.model
    angles = [math.atan2(*model.body(f"f{k}/proximal").pos[[1, 0]]) for k in (1, 2, 3)]
    np.testing.assert_allclose(np.degrees(angles), [0, 120, -120], atol=1e-9)
    walker = build_file(
        _tree(
            tmp_path,
            "root: {name: body, use: segment}\nmodules:\n"
            "  - {name: right_arm, use: leg, attach: body.front_right, mirror: true}\n",
            "w.yaml",
        )
    )
    assert [m.name for m in walker.partition.modules] == ["right_arm", "left_arm"]
    assert walker.model.body("right_arm/thigh").pos[1] < 0 < walker.model.body("left_arm/thigh").pos[1]


# --- refusals that name the field --------------------------------------------------------------


def test_existing_type_with_another_structure_is_refused_naming_both(tmp_path):
    body = (
        "root: {name: torso, use: segment}\nmodules:\n"
        "  - {name: front_left_leg, use: leg, attach: torso.front_left, mirror: true}\n"
        "  - name: back_left_leg\n    use: leg\n    attach: torso.back_left\n"
        "    links: [{name: thigh, joints: [{name: hip}]}]\n"
    )
    path = _tree(tmp_path, body)
    [(field, message)] = _refused(path)
    assert field == "modules.1.type"
    assert "front_left_leg" in message and "back_left_leg" in message and "type 'leg'" in message
    # the builder's own check, for a spec that never went through the loader's
    spec = TreeSpec.model_validate(yaml.safe_load(path.read_text()))
    with pytest.raises(SpecError, match="front_left_leg.*back_left_leg"):
        build(spec)


def test_another_type_with_another_structure_builds(tmp_path):
    body = (
        "root: {name: torso, use: segment}\nmodules:\n"
        "  - {name: front_left_leg, use: leg, attach: torso.front_left, mirror: true}\n"
        "  - name: back_left_leg\n    use: leg\n    type: stub\n    attach: torso.back_left\n"
        "    links: [{name: thigh, joints: [{name: hip}]}]\n"
    )
    robot = build_file(_tree(tmp_path, body))
    assert robot.partition.types == {"leg": ("hip_yaw", "hip_pitch", "knee"), "stub": ("hip",)}


REFUSED = {
    "unknown_site": (
        "  - {name: a_left, use: leg, attach: torso.left}\n"
        "  - {name: b_left, use: leg, attach: torso.front_left}\n"
        "  - {name: c_left, use: leg, attach: torso.rear_left}\n",
        "modules.2.attach",
        ["unknown site 'rear_left'", "back_left", "front_right"],
    ),
    "unknown_use": (
        "  - {name: a, use: tentacle, attach: torso.left}\n",
        "modules.0.use",
        ["'tentacle'", "segment, leg, finger, head"],
    ),
    "cycle": (
        "  - {name: a, use: segment, attach: b.back}\n  - {name: b, use: segment, attach: a.back}\n",
        "modules.0.attach",
        ["attach cycle: a -> b -> a", "root 'torso'"],
    ),
    "self_cycle": (
        "  - {name: a, use: segment, attach: a.back}\n",
        "modules.0.attach",
        ["attach cycle: a -> a"],
    ),
    "unknown_parent": (
        "  - {name: a, use: segment, attach: tail.back}\n",
        "modules.0.attach",
        ["unknown module 'tail'", "torso"],
    ),
    "wrong_kind_at_site": (
        "  - {name: a, use: leg, attach: torso.back}\n",
        "modules.0.attach",
        ["takes a segment, not a leg", "left, right"],
    ),
    "site_taken": (
        "  - {name: t, use: segment, attach: torso.back, repeat: 2}\n  - {name: u, use: segment, attach: t.back}\n",
        "modules.1.attach",
        ["already holds 't1'", "last instance"],
    ),
    "mirror_name": (
        "  - {name: leg, use: leg, attach: torso.left, mirror: true}\n",
        "modules.0.name",
        ["left or right"],
    ),
    "unknown_key": (
        "  - {name: a, use: leg, attach: torso.left, linkz: []}\n",
        "modules.0.linkz",
        ["did you mean 'links'"],
    ),
    "bad_link": (
        "  - {name: a, use: leg, attach: torso.left, links: [{name: x, length: -1, joints: [{name: j}]}]}\n",
        "modules.0.links.0.length",
        ["greater than 0"],
    ),
    "arm_not_root": (
        "  - {name: a, use: arm, attach: torso.left}\n",
        "modules.0.use",
        ["claw's base"],
    ),
    "misspelt_use": (
        "  - {name: a, use: legg, attach: torso.left}\n",
        "modules.0.use",
        ["(got 'legg')", "did you mean 'leg'?"],
    ),
}


@pytest.mark.parametrize("case", REFUSED, ids=list(REFUSED))
def test_refused_naming_the_field(tmp_path, case):
    modules, field, phrases = REFUSED[case]
    problems = _refused(_tree(tmp_path, "root: {name: torso, use: segment}\nmodules:\n" + modules))
    assert [f for f, _ in problems] == [field], problems
    for phrase in phrases:
        assert phrase in problems[0][1]


def test_root_must_be_a_segment_or_an_arm_without_joints(tmp_path):
    assert _refused(_tree(tmp_path, "root: {name: r, use: leg}\n"))[0][0] == "root.use"
    joints = "root: {name: r, use: segment, joints: [{name: yaw}]}\n"
    assert _refused(_tree(tmp_path, joints))[0][0] == "root.joints"


def test_too_many_joints_is_refused_before_anything_is_built(tmp_path):
    joints = ", ".join(f"{{name: j{k}}}" for k in range(6))
    links = ", ".join(f"{{name: l{k}, joints: [{joints.replace('j', f'j{k}_')}]}}" for k in range(4))
    body = (
        "root: {name: torso, use: segment}\nmodules:\n"
        "  - {name: t, use: segment, attach: torso.back, repeat: 32}\n"
        f"  - {{name: a_left, use: leg, attach: t.left, mirror: true, links: [{links}]}}\n"
    )
    [(field, message)] = _refused(_tree(tmp_path, body))
    assert field == "modules" and str(MAX_ROBOT_JOINTS) in message


def test_field_of_a_mujoco_element():
    spec = load_robot(ROBOTS / "hexapod.yaml")
    root = expand(spec, MAX_ROBOT_JOINTS)
    assert field_of_instance(root, "front_right_leg/shin") == "modules.0.links.1"
    assert field_of_instance(root, "back_left_leg/hip_yaw") == "modules.2"
    assert field_of_instance(root, "torso/geom") == "root"


# --- the families are trees, and build what they built -----------------------------------------


def _legacy_build(spec):
    """The body-plan assembly as it was before trees (morphogen/build/assemble.py at e2d2611)."""
    mjspec = mujoco.MjSpec()
    mjspec.modelname = spec.name
    mjspec.compiler.degree = False
    mjspec.compiler.autolimits = True
    mjspec.option.timestep = spec.physics.timestep
    mjspec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    ctx = BuildContext(mjspec=mjspec, friction=spec.physics.friction)
    if spec.kind == "claw":
        palm = mods.add_arm_and_palm(ctx, ctx.mjspec.worldbody, spec.arm, spec.palm)
        for i in range(spec.fingers):
            angle = 2 * math.pi * i / spec.fingers
            mods.add_finger(ctx, palm, f"finger{i}", spec.finger, spec.palm, angle)
        root = "palm"
    else:
        if spec.kind == "centipede":
            plan = [(spec.segment, spec.leg)] * spec.segments
        elif spec.kind == "worm":
            plan = [(spec.segment, None)] * spec.segments
        else:
            plan = [(spec.worm_segment, None)] * spec.worm_segments
            plan += [(spec.segment, spec.leg)] * spec.legged_segments
        root = _legacy_chain(ctx, plan, spec.head)
    mjspec.add_key(name="home", qpos=ctx.qpos_home)
    partition = Partition(
        robot=spec.name,
        root_body=root,
        types={t: tuple(s for s, _ in slots) for t, slots in ctx.type_slots.items()},
        modules=tuple(ctx.modules),
    )
    model = mjspec.compile()
    choice = spec.physics.jacobian
    if choice == "auto":
        choice = "sparse" if model.nv >= SPARSE_FROM_DOFS else "dense"
    sparse = mujoco.mjtJacobian.mjJAC_SPARSE
    mjspec.option.jacobian = sparse if choice == "sparse" else mujoco.mjtJacobian.mjJAC_DENSE
    return mjspec.to_xml(), partition


def _legacy_chain(ctx, plan, head) -> str:
    def height(seg, leg):
        return max(seg.radius, mods.leg_drop(leg) if leg is not None else 0.0) + 0.01

    z = max(height(seg, leg) for seg, leg in plan)
    ctx.qpos_home.extend([0.0, 0.0, z, 1.0, 0.0, 0.0, 0.0])
    parent, pos = ctx.mjspec.worldbody, (0.0, 0.0, z)
    for i, (seg, leg) in enumerate(plan):
        name = f"seg{i}"
        body = mods.add_segment(ctx, parent, name, seg, pos, root=(i == 0))
        if i == 0 and head is not None:
            mods.add_head(ctx, body, name, seg, head)
        if leg is not None:
            for side, label in ((1, "left"), (-1, "right")):
                mods.add_leg(ctx, body, f"{name}/{label}_leg", leg, (0.0, side * seg.radius, 0.0), side)
        if i + 1 < len(plan):
            nxt = plan[i + 1][0]
            pos = (-(seg.length / 2 + seg.radius + seg.gap + nxt.length / 2 + nxt.radius), 0.0, 0.0)
        parent = body
    return "seg0"


def _variants():
    """The shipped family robots, and family specs the shipped files leave at their defaults."""
    specs = [load_robot(p) for p in FAMILY_FILES]
    c6, worm, hybrid, claw = (
        load_robot(ROBOTS / f"{n}.yaml") for n in ("centipede-6", "worm-6", "hybrid-6", "claw-4")
    )
    seg = c6.segment.model_copy(update={"shape": "box", "length": 0.23, "radius": 0.07, "gap": 0.013})
    specs += [
        c6.model_copy(update={"name": "c1", "segments": 1, "head": None}),
        c6.model_copy(
            update={"name": "cbox", "segment": seg, "leg": c6.leg.model_copy(update={"type": "paw"})}
        ),
        worm.model_copy(update={"name": "w2", "segments": 2, "segment": seg}),
        hybrid.model_copy(update={"name": "h1", "worm_segments": 1, "worm_segment": seg}),
        claw.model_copy(update={"name": "k1", "fingers": 1}),
        claw.model_copy(update={"name": "k7", "fingers": 7}),
    ]
    return specs


@pytest.mark.parametrize("spec", _variants(), ids=lambda s: s.name)
def test_families_build_through_the_tree_byte_for_byte_as_before(spec):
    assert family_tree(spec).kind == "tree"
    robot = build(spec)
    xml, partition = _legacy_build(spec)
    assert robot.xml == xml  # exact bytes: the same floats, computed the same way
    assert robot.partition == partition
    assert robot.partition.to_json() == partition.to_json()


def test_every_shipped_robot_is_a_family_or_a_tree():
    kinds = {p.stem: load_robot(p).kind for p in ROBOT_FILES}
    assert {kinds[n] for n in ("quadruped", "hexapod", "claw-thumb")} == {"tree"}
    assert len(FAMILY_FILES) == 12
