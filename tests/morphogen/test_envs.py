"""The batched env: layout matches the partition, batch == N single envs, robustness options,
Gymnasium registration and checker, video."""

from __future__ import annotations

import os
import re
import sys

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from _envs_common import built, skip_without_offscreen_gl, torque_claw  # noqa: E402
from gymnasium.utils.env_checker import check_env  # noqa: E402

import morphogen  # noqa: E402, F401  (registers the gym envs)
from morphogen.envs import EnvOptions, LocomotionEnv, make_env  # noqa: E402
from morphogen.envs.batched import LOCAL_DIM  # noqa: E402
from morphogen.tasks import GraspTask, LocomotionTask  # noqa: E402


@pytest.mark.parametrize(
    ("robot", "task"),
    [
        ("centipede-6", "locomotion-frozen"),
        ("worm-6", "locomotion-flat"),
        ("hybrid-6", "locomotion-gap"),
        ("claw-4", "grasp-cube"),
    ],
)
def test_observation_structure_matches_partition(robot, task):
    env = make_env(built(robot), task, num_envs=2)
    part, st = env.robot.partition, env.observation_structure
    assert st.n_joints == len(part.joints) == env.act_dim
    assert st.local_dim == LOCAL_DIM == 14 == sum(n for _, n in st.local_fields)
    assert st.global_dim == sum(n for _, n in st.global_fields) == (24 if robot.startswith("claw") else 16)
    assert st.size == env.obs_dim == st.global_dim + 14 * st.n_joints
    assert [m.name for m in st.modules] == [m.name for m in part.modules]
    flat = [j for m in st.modules for j in m.joint_ids]
    assert flat == list(range(st.n_joints))
    assert all(len(s.joint_ids) == len(m.joints) for s, m in zip(st.modules, part.modules, strict=True))
    obs = env.reset()
    local = obs[:, st.local_index]  # [N, n_joints, 14]
    np.testing.assert_allclose(local[..., 0], env.sim.qpos[:, env.idx.joint_qpos], atol=1e-6)
    np.testing.assert_allclose(local[..., 1], env.sim.qvel[:, env.idx.joint_dof], atol=1e-6)
    rot = local[..., 2:11].reshape(2, -1, 3, 3)  # relative rotations are orthonormal
    np.testing.assert_allclose(
        rot @ rot.transpose(0, 1, 3, 2), np.broadcast_to(np.eye(3), rot.shape), atol=1e-5
    )


def test_actions_follow_partition_order():
    env = make_env(built("centipede-6"), num_envs=1)
    env.reset()
    action = np.linspace(-1, 1, env.act_dim)[None]
    env.step(action)
    for k, name in enumerate(env.robot.partition.actuators):
        assert env.sim.ctrl[0, env.model.actuator(name).id] == pytest.approx(action[0, k])


def test_batched_equals_single_envs_with_same_seeds():
    task = LocomotionTask(name="short", terrain="ridged", episode_steps=7)  # auto-resets mid-run
    n, seed = 3, 11
    batch = make_env(built("centipede-6"), task, num_envs=n, seed=seed)
    singles = [make_env(built("centipede-6"), task, num_envs=1, seed=seed + i) for i in range(n)]
    obs = batch.reset()
    np.testing.assert_array_equal(obs, np.concatenate([s.reset() for s in singles]))
    rng = np.random.default_rng(0)
    for _ in range(16):
        actions = rng.uniform(-1, 1, (n, batch.act_dim))
        obs, reward, term, trunc, _ = batch.step(actions)
        outs = [s.step(actions[i : i + 1]) for i, s in enumerate(singles)]
        np.testing.assert_allclose(obs, np.concatenate([o[0] for o in outs]), atol=1e-6)
        np.testing.assert_allclose(reward, np.concatenate([o[1] for o in outs]), atol=1e-9)
        np.testing.assert_array_equal(trunc, np.concatenate([o[3] for o in outs]))


def test_batch_physics_equals_plain_mjdata():
    env = make_env(built("claw-4"), "grasp-cube", num_envs=2, seed=0)
    env.reset()
    data = mujoco.MjData(env.model)
    data.qpos[:], data.qvel[:] = env.sim.qpos[1], env.sim.qvel[1]
    rng = np.random.default_rng(1)
    for _ in range(10):
        env.step(rng.uniform(-1, 1, (2, env.act_dim)))
        data.ctrl[:] = env.sim.ctrl[1]
        mujoco.mj_step(env.model, data, env.config.frame_skip)
        np.testing.assert_allclose(env.sim.qpos[1], data.qpos, atol=1e-9)


def test_reset_is_seeded():
    a = make_env(built("centipede-6"), num_envs=2, seed=3).reset()
    b = make_env(built("centipede-6"), num_envs=2, seed=3).reset()
    c = make_env(built("centipede-6"), num_envs=2, seed=4).reset()
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c) and not np.array_equal(a[0], a[1])


def test_locomotion_terminates_a_flipped_robot_and_resets_it():
    """Flip termination: root up-axis z < flip_threshold. Env 0 is put upside down (its free
    joint's quaternion half a turn about x), env 1 stays upright; one step."""
    env = make_env(built("centipede-6"), "locomotion-flat", num_envs=2, seed=0)
    env.reset()
    root = env.model.body(env.robot.partition.root_body).id
    adr = env.model.jnt_qposadr[env.model.body_jntadr[root]]
    assert env.model.jnt_type[env.model.body_jntadr[root]] == mujoco.mjtJoint.mjJNT_FREE
    env.sim.qpos[0, adr + 3 : adr + 7] = [0.0, 1.0, 0.0, 0.0]
    threshold = env.task.config.flip_threshold
    obs, _, terminated, truncated, info = env.step(np.zeros((2, env.act_dim)))
    assert terminated.tolist() == [True, False] and not truncated.any()
    assert info["_final_obs"].tolist() == [True, False]
    up_z = 8  # global obs: the root rotation row-major first, [2, 2] = root z-axis . world z
    assert info["final_obs"][0, up_z] < threshold < info["final_obs"][1, up_z]
    # env 0 was reset (upright, step counter back to 0); env 1 carries on
    assert env.steps.tolist() == [0, 1]
    assert env.sim.xmat[0, root, 8] > 0.9 and obs[0, up_z] == pytest.approx(env.sim.xmat[0, root, 8])
    np.testing.assert_array_equal(obs[1], info["final_obs"][1])
    _, _, terminated, _, _ = env.step(np.zeros((2, env.act_dim)))
    assert not terminated.any()


def test_broken_joint_actuator_has_no_effect():
    broken = "seg1/left_leg/knee"
    env = make_env(built("centipede-6"), num_envs=2, seed=0, broken_joints=[broken])
    qfrc = env.batch.bind("qfrc_actuator")
    env.reset()
    env.sim.qpos[1], env.sim.qvel[1] = env.sim.qpos[0], env.sim.qvel[0]  # same start state
    env.batch.forward()
    k = env.robot.partition.joints.index(broken)
    dof = env.idx.joint_dof[k]
    actions = np.ones((2, env.act_dim))
    actions[1, k] = -1.0  # env 1 differs only in the broken joint's command
    for _ in range(5):
        env.step(actions)
        assert np.all(qfrc[:, dof] == 0.0)
        assert np.abs(qfrc[:, env.idx.joint_dof[k - 1]]).min() > 0  # its neighbours still act
        np.testing.assert_array_equal(env.sim.qpos[0], env.sim.qpos[1])


def test_broken_joint_has_no_effect_in_relative_grasp_mode():
    """A broken servo's gear and ctrl are 0, so its relative target changes nothing."""
    broken = "finger1/base"
    env = make_env(built("claw-4"), "grasp-cube", num_envs=2, seed=0, broken_joints=[broken])
    assert env.config.action_mode == "relative"
    qfrc = env.batch.bind("qfrc_actuator")
    env.reset()
    env.sim.qpos[1], env.sim.qvel[1] = env.sim.qpos[0], env.sim.qvel[0]  # same start state
    env.batch.forward()
    k = env.robot.partition.joints.index(broken)
    dof, a = env.idx.joint_dof[k], env.idx.actuator[k]
    actions = np.ones((2, env.act_dim))
    actions[1, k] = -1.0  # env 1 differs only in the broken joint's command
    for _ in range(5):
        env.step(actions)
        assert np.all(env.sim.ctrl[:, a] == 0.0) and np.all(qfrc[:, dof] == 0.0)
        assert np.abs(qfrc[:, env.idx.joint_dof[k + 1]]).min() > 0  # its finger's tip still acts
        np.testing.assert_array_equal(env.sim.qpos[0], env.sim.qpos[1])


def test_relative_grasp_mode_needs_position_servos_and_names_the_other_joints():
    with pytest.raises(ValueError, match="claw-4-torque") as err:
        make_env(torque_claw(), "grasp-cube", num_envs=1)
    message = str(err.value)
    for joint in torque_claw().partition.joints:
        assert f"{joint} (motor)" in message
    assert "`actuator: position`" in message and "action_mode: absolute" in message
    # Only the joints without a servo are named: a claw whose lift alone is a motor.
    spec = built("claw-4").spec
    arm = spec.arm.model_copy(update={"joints": torque_claw().spec.arm.joints})
    mixed = morphogen.build(spec.model_copy(update={"name": "claw-motor-lift", "arm": arm}))
    with pytest.raises(ValueError, match=r"'claw-motor-lift' has other actuators on arm/lift \(motor\);"):
        make_env(mixed, "grasp-cube", num_envs=1)
    # The torque claw still runs absolute grasp tasks (and the servo claw does too).
    absolute = GraspTask(name="abs", action_mode="absolute")
    assert make_env(torque_claw(), absolute, num_envs=1).act_dim == 9


def test_relative_grasp_mode_ctrl_limit_scales_the_step_and_strength_scales_the_servos():
    base = make_env(built("claw-4"), "grasp-cube", num_envs=1)
    weak = make_env(built("claw-4"), "grasp-cube", num_envs=1, actuator_strength=0.5, ctrl_limit=0.25)
    ids = base.idx.actuator
    # A servo's gear stays 1 (its target stays ctrl); its kp and kv are halved.
    assert np.all(weak.model.actuator_gear[ids, 0] == 1.0)
    np.testing.assert_allclose(weak.model.actuator_gainprm[ids, 0], 0.5 * base.model.actuator_gainprm[ids, 0])
    np.testing.assert_allclose(
        weak.model.actuator_biasprm[ids, 1:3], 0.5 * base.model.actuator_biasprm[ids, 1:3]
    )
    weak.reset()
    q = weak.sim.qpos[0, weak.idx.joint_qpos].copy()
    weak.step(np.ones((1, weak.act_dim)))
    lo, hi = weak.model.actuator_ctrlrange[ids].T
    np.testing.assert_allclose(weak.sim.ctrl[0, ids], np.clip(q + 0.25 * 0.12, lo, hi), atol=1e-15)


def test_unknown_broken_joint_and_option_are_errors():
    with pytest.raises(ValueError, match="not actuated joints"):
        make_env(built("centipede-6"), num_envs=1, broken_joints=["seg9/knee"])
    with pytest.raises(TypeError, match="unknown env options"):
        make_env(built("centipede-6"), num_envs=1, obs_noise=0.1)


def test_unknown_local_frame_is_an_error_naming_the_valid_ones():
    with pytest.raises(
        ValueError,
        match=r"local_frame must be one of \['module', 'module-relative', 'root', 'rest'\].*'world'",
    ):
        make_env(built("centipede-6"), num_envs=1, local_frame="world")
    assert EnvOptions().local_frame == "module"
    assert EnvOptions.from_kwargs({"local_frame": "root"}).local_frame == "root"


def test_drop_joint_velocities_and_obs_noise():
    clean = make_env(built("centipede-6"), num_envs=2, seed=0)
    dropped = make_env(built("centipede-6"), num_envs=2, seed=0, drop_joint_velocities=True)
    noisy = make_env(built("centipede-6"), num_envs=2, seed=0, obs_noise_std=0.05)
    a = np.full((2, clean.act_dim), 0.5)
    clean.reset(), dropped.reset(), noisy.reset()
    o_clean, o_drop, o_noisy = clean.step(a)[0], dropped.step(a)[0], noisy.step(a)[0]
    vel = clean.observation_structure.local_index[:, 1]
    assert np.all(o_drop[:, vel] == 0) and np.abs(o_clean[:, vel]).max() > 0
    others = np.setdiff1d(np.arange(clean.obs_dim), vel)
    np.testing.assert_array_equal(o_drop[:, others], o_clean[:, others])
    assert 0.03 < np.std(o_noisy - o_clean) < 0.07


def test_actuator_strength_and_ctrl_limit():
    base = make_env(built("centipede-6"), num_envs=1)
    weak = make_env(built("centipede-6"), num_envs=1, actuator_strength=0.5, ctrl_limit=0.25)
    ids = base.idx.actuator
    np.testing.assert_allclose(weak.model.actuator_gear[ids, 0], 0.5 * base.model.actuator_gear[ids, 0])
    weak.reset()
    weak.step(np.ones((1, weak.act_dim)))
    lo, hi = weak.model.actuator_ctrlrange[ids].T
    np.testing.assert_allclose(weak.sim.ctrl[0, ids], (lo + hi) / 2 + 0.25 * (hi - lo) / 2)


@pytest.mark.filterwarnings("ignore:.*Box observation space m:UserWarning")
@pytest.mark.parametrize(
    ("env_id", "robot", "task"),
    [
        ("morphogen/Locomotion-v0", "robots/centipede-6.yaml", "locomotion-frozen"),
        ("morphogen/Grasp-v0", "robots/claw-4.yaml", "grasp-sphere"),
    ],
)
def test_gym_make_and_check_env(env_id, robot, task):
    env = gym.make(env_id, robot=str(morphogen_root() / robot), task=task)
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=0)
    obs2, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert obs.shape == env.observation_space.shape and np.isfinite(obs2).all()
    assert reward == pytest.approx(sum(info["reward_terms"].values()))
    env.close()


def test_gym_env_docstring_has_tables():
    doc = LocomotionEnv.__doc__
    assert "## Observation space" in doc and "## Action space" in doc and "forward_velocity" in doc


def test_render_and_video(tmp_path):
    from morphogen.envs.video import record

    skip_without_offscreen_gl()  # the one reason to skip; any other failure fails the test
    env = LocomotionEnv(built("centipede-6"), render_mode="rgb_array", width=64, height=48)
    env.reset(seed=0)
    frame = env.render()
    env.close()
    assert frame.shape == (48, 64, 3) and frame.std() > 0
    task = LocomotionTask(name="short", episode_steps=4)
    for name in ("ep.mp4", "ep.gif"):
        path = record(built("centipede-6"), task, tmp_path / name, width=64, height=48)
        assert path == tmp_path / name and path.stat().st_size > 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ep.gif", "ep.mp4"]  # no temp files left


@pytest.mark.parametrize(
    ("name", "message"),
    [("ep.mp4", "pip install imageio-ffmpeg"), ("ep.avi", ".mp4 or .gif"), ("ep", ".mp4 or .gif")],
)
def test_video_refuses_what_it_cannot_write_and_writes_nothing(tmp_path, monkeypatch, name, message):
    """No mp4 writer: an error naming the fix, never a gif in its place (and no rendering)."""
    from morphogen.envs.video import VideoError, record, video_problem

    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # `import imageio_ffmpeg` fails
    with pytest.raises(VideoError, match=re.escape(message)):
        record(built("centipede-6"), LocomotionTask(name="short", episode_steps=4), tmp_path / name)
    assert list(tmp_path.iterdir()) == []
    assert video_problem(tmp_path / "ep.gif") is None  # a gif asked for needs no ffmpeg


def morphogen_root():
    from _envs_common import ROOT

    return ROOT
