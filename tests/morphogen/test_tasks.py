"""Every shipped robot runs every task it fits; task selection, task YAML, terrains, success."""

from __future__ import annotations

import numpy as np
import pytest
from _envs_common import ROOT, built, robot_task_pairs

import morphogen
from morphogen.build.terrain import terrain_profile
from morphogen.envs import make_env
from morphogen.errors import SpecError
from morphogen.tasks import TASKS, GraspTask, LocomotionTask, get_task, load_task


@pytest.mark.parametrize(("robot", "task"), robot_task_pairs())
def test_full_episode_random_actions(robot, task):
    env = make_env(built(robot), task, num_envs=2, seed=1)
    obs = env.reset()
    assert obs.shape == (2, env.obs_dim) and obs.dtype == np.float32
    rng = np.random.default_rng(0)
    age = np.zeros(2, dtype=int)  # control steps into each env's current episode
    for _ in range(env.config.episode_steps + 1):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, (2, env.act_dim)))
        age += 1
        assert np.isfinite(obs).all() and np.isfinite(reward).all()
        terms = info["reward_terms"]
        np.testing.assert_allclose(reward, sum(terms.values()), rtol=0, atol=1e-12)
        np.testing.assert_allclose(info["eval_return_term"], reward - terms["action_penalty"], atol=1e-12)
        np.testing.assert_array_equal(truncated, age == env.config.episode_steps)
        if (terminated | truncated).any():
            assert np.isfinite(info["final_obs"]).all()
        age[terminated | truncated] = 0
    assert (age < env.config.episode_steps).all(), "every episode ended by its length"


def test_unknown_task_lists_valid_names():
    with pytest.raises(ValueError, match="locomotion-gap") as err:
        get_task("locomotion-lava")
    assert "grasp-cube" in str(err.value)


def test_task_that_does_not_fit_the_robot():
    with pytest.raises(ValueError, match="claw"):
        make_env(built("centipede-6"), "grasp-cube", num_envs=1)
    with pytest.raises(ValueError, match="walker"):
        make_env(built("claw-4"), "locomotion-frozen", num_envs=1)


def test_task_yaml_extends_and_forbids_extra(tmp_path):
    path = tmp_path / "short.yaml"
    path.write_text("extends: locomotion-ridged\nepisode_steps: 16\nterrain_seed: 3\n")
    task = load_task(path)
    assert isinstance(task, LocomotionTask) and task.terrain == "ridged" and task.episode_steps == 16
    assert get_task(str(path)) == task
    bad = tmp_path / "bad.yaml"
    bad.write_text("kind: grasp\nobject: cube\nlift_hieght: 1\n")
    with pytest.raises(SpecError, match="lift_hieght"):
        load_task(bad)


def test_grasp_tasks_default_to_relative_actions_and_locomotion_has_no_action_mode(tmp_path):
    assert all(
        t.action_mode == "relative" and t.relative_scale == 0.12 for t in TASKS.values() if t.kind == "grasp"
    )
    assert "action_mode" not in LocomotionTask.model_fields
    path = tmp_path / "absolute.yaml"
    path.write_text("extends: grasp-cube\naction_mode: absolute\n")
    assert load_task(path).action_mode == "absolute"
    for bad in ("action_mode: torque", "relative_scale: 0"):
        path.write_text(f"extends: grasp-cube\n{bad}\n")
        with pytest.raises(SpecError, match=bad.split(":")[0]):
            load_task(path)


def test_scripted_grasp_lifts_the_cube():
    """The shipped claw's position servos can grasp: an open-loop relative-action script (open
    the fingers while lowering, close them, lift) takes the cube past the success height."""
    env = make_env(built("claw-4"), "grasp-cube", num_envs=1, seed=0)
    env.reset()
    joints = env.robot.partition.joints
    lift = [k for k, j in enumerate(joints) if j.endswith("/lift")]
    fingers = [k for k, j in enumerate(joints) if j.endswith(("/base", "/tip"))]
    script = [(10, -1.0, -0.3), (25, 0.0, 1.0), (20, 1.0, 1.0)]  # (steps, lift action, finger action)
    heights, successes = [], []
    for steps, lift_action, finger_action in script:
        action = np.zeros((1, env.act_dim))
        action[0, lift], action[0, fingers] = lift_action, finger_action
        for _ in range(steps):
            obs, _, terminated, truncated, info = env.step(action)
            assert not terminated[0] and not truncated[0] and np.isfinite(obs).all()
            heights.append(env.sim.xpos[0, env.task.object, 2] - env.task.rest_z)
            successes.append(info["success"][0])
    assert heights[9] < 0.005, "the cube stays on the table while the claw comes down"
    assert successes[-1] and heights[-1] > env.config.target_lift + 0.1  # measured: 0.28 m
    assert 30 < successes.index(True) < 50  # measured: from step 39 on
    assert int(env.batch.warning[0, :, 1].sum()) == 0


def test_named_tasks_are_the_documented_ones():
    assert {
        "locomotion-frozen",
        "locomotion-ridged",
        "locomotion-gap",
        "locomotion-stepped",
        "grasp-cube",
        "grasp-sphere",
    } <= set(TASKS)
    assert TASKS["locomotion-frozen"].friction < TASKS["locomotion-ridged"].friction


@pytest.mark.parametrize("kind", ["ridged", "gap", "stepped"])
def test_terrain_seeded_and_flat_at_start(kind):
    x, z1 = terrain_profile(kind, seed=0)
    _, z2 = terrain_profile(kind, seed=0)
    _, z3 = terrain_profile(kind, seed=1)
    np.testing.assert_array_equal(z1, z2)
    assert not np.array_equal(z1, z3)
    assert np.all(z1[x < 0.5] == 0) and np.ptp(z1) > 0.01


def test_frozen_floor_is_slippery():
    model = make_env(built("centipede-6"), "locomotion-frozen", num_envs=1).model
    floor = model.geom("floor")
    assert floor.friction[0] == pytest.approx(0.3) and floor.priority[0] > 0


@pytest.mark.parametrize("task", ["grasp-cube", "grasp-sphere"])
def test_claw_doing_nothing_never_succeeds(task):
    env = make_env(built("claw-4"), task, num_envs=4, seed=0)
    env.reset()
    for _ in range(env.config.episode_steps):
        _, _, terminated, truncated, info = env.step(np.zeros((4, env.act_dim)))
    assert truncated.all() and not info["success"].any()
    assert (info["reward_terms"]["lift"] == 0).all()


def test_fingertips_are_the_finger_modules_whatever_their_type(tmp_path):
    """Tips are picked by module kind: an arm (and fingers) renamed by `type:` change nothing."""
    path = tmp_path / "claw-renamed.yaml"
    path.write_text(
        f"extends: {ROOT / 'robots/claw-4.yaml'}\nname: claw-renamed\n"
        "arm: {type: lifter}\nfinger: {type: digit}\n"
    )
    robot = morphogen.build_file(path, allow_outside=True)  # extends the shipped claw-4
    assert [m.type for m in robot.partition.modules] == ["lifter"] + ["digit"] * 4
    env = make_env(robot, "grasp-cube", num_envs=1)
    tips = [env.model.geom(g).bodyid[0] for g in env.task.tip_geoms]
    assert tips == [env.model.body(f"finger{i}/distal").id for i in range(4)]


def test_lifted_object_counts_as_success():
    env = make_env(built("claw-4"), GraspTask(name="t", episode_steps=3), num_envs=2)
    env.reset()
    obj = env.model.body("object")
    qpos_adr = env.model.jnt_qposadr[obj.jntadr[0]]
    env.sim.qpos[0, qpos_adr + 2] += 0.5  # teleport env 0's object high above the table
    env.sim.qvel[0, :] = 0
    env.batch.forward()
    _, _, _, _, info = env.step(np.zeros((2, env.act_dim)))
    assert info["success"][0] and not info["success"][1]
    assert info["reward_terms"]["lift"][0] == pytest.approx(env.config.lift_weight)


def test_the_gated_lift_is_paid_only_while_every_fingertip_is_at_the_object():
    """grasp-cube-gated (the reference's reward shape): a cube teleported above the table, away
    from the fingers, earns no lift; the scripted grasp of the test above earns it, unclipped,
    once the closed fingers carry the cube up."""
    config = TASKS["grasp-cube-gated"]
    assert config.lift_gate > 0 and not config.lift_clip and config.reset_noise == 0
    env = make_env(built("claw-4"), config, num_envs=1, seed=0)
    env.reset()
    obj = env.model.body("object")
    env.sim.qpos[0, env.model.jnt_qposadr[obj.jntadr[0]] + 2] += 0.5
    env.sim.qvel[0, :] = 0
    env.batch.forward()
    _, _, _, _, info = env.step(np.zeros((1, env.act_dim)))
    assert info["success"][0] and info["reward_terms"]["lift"][0] == 0.0

    env.reset()
    joints = env.robot.partition.joints
    lift = [k for k, j in enumerate(joints) if j.endswith("/lift")]
    fingers = [k for k, j in enumerate(joints) if j.endswith(("/base", "/tip"))]
    paid = []
    for steps, lift_action, finger_action in [(10, -1.0, -0.3), (25, 0.0, 1.0), (20, 1.0, 1.0)]:
        action = np.zeros((1, env.act_dim))
        action[0, lift], action[0, fingers] = lift_action, finger_action
        for _ in range(steps):
            _, _, _, _, info = env.step(action)
            tips = env.sim.geom_xpos[0, env.task.tip_geoms] - env.sim.xpos[0, env.task.object]
            near = bool((np.linalg.norm(tips, axis=1) < config.lift_gate).all())
            height = env.sim.xpos[0, env.task.object, 2] - env.task.rest_z
            expected = config.lift_weight * height / config.target_lift if near else 0.0
            assert info["reward_terms"]["lift"][0] == pytest.approx(expected, abs=1e-9)
            paid.append(info["reward_terms"]["lift"][0])
    assert (
        paid[9] == pytest.approx(0.0, abs=0.5) and paid[-1] > config.lift_weight
    )  # lifted past target_lift, unclipped
