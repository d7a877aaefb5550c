"""The compiled step kernels against plain MuJoCo and numpy, one env's MjData at a time.

The kernels are the only implementation of the observations and rewards, so these oracles are
written independently here: matrix products of MjData fields and MuJoCo's own
`mj_objectVelocity`, not a second copy of the kernels' loops.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from _envs_common import built, torque_claw

from morphogen.envs import make_env
from morphogen.tasks import GraspTask, LocomotionTask


def _stepped(robot: str, task: str, n: int = 3, steps: int = 5, **options):
    """An env after `steps` random steps, its MjData per env before and after the last one."""
    env = make_env(built(robot), task, num_envs=n, seed=2, **options)
    env.reset()
    rng = np.random.default_rng(0)
    for _ in range(steps - 1):
        env.step(rng.uniform(-1, 1, (n, env.act_dim)))
    before = [env.batch.get_data(i) for i in range(n)]
    action = rng.uniform(-1.5, 1.5, (n, env.act_dim))  # beyond [-1, 1]: the env clips
    obs, _, terminated, _, info = env.step(action)
    assert not terminated.any() and "final_obs" not in info, "pick steps that end no episode"
    return env, before, [env.batch.get_data(i) for i in range(n)], np.clip(action, -1, 1), obs, info


def _expected_local_root(env, d: mujoco.MjData) -> np.ndarray:
    """local_frame="root" (the formula before the module frame became the default)."""
    rows = []
    root = env.idx.root_body
    r_root = d.xmat[root].reshape(3, 3)
    for j, body in enumerate(env.idx.joint_body):
        rel_rot = r_root.T @ d.xmat[body].reshape(3, 3)
        rel_pos = r_root.T @ (d.xpos[body] - d.xpos[root])
        rows.append([d.qpos[env.idx.joint_qpos[j]], d.qvel[env.idx.joint_dof[j]], *rel_rot.ravel(), *rel_pos])
    return np.array(rows)


def _first_bodies(env) -> list[int]:
    """Per joint (partition order), the body of its module's first joint, looked up by name."""
    return [env.model.joint(m.joints[0]).bodyid[0] for m in env.robot.partition.modules for _ in m.joints]


def _expected_local_module(env, d: mujoco.MjData) -> np.ndarray:
    """local_frame="module" (the MeMo reference's): world rotation, p_first - p_body (world)."""
    rows = []
    for name, first in zip(env.robot.partition.joints, _first_bodies(env), strict=True):
        joint = env.model.joint(name)
        body = joint.bodyid[0]
        rows.append(
            [
                d.qpos[joint.qposadr[0]],
                d.qvel[joint.dofadr[0]],
                *d.xmat[body],
                *(d.xpos[first] - d.xpos[body]),
            ]
        )
    return np.array(rows)


def _expected_local_module_relative(env, d: mujoco.MjData) -> np.ndarray:
    """local_frame="module-relative" (the reference's grasping envs): R_first^T R_body, and
    p_first - p_body (world) as in the module frame."""
    rows = _expected_local_module(env, d)
    for j, (name, first) in enumerate(zip(env.robot.partition.joints, _first_bodies(env), strict=True)):
        body = env.model.joint(name).bodyid[0]
        rows[j, 2:11] = (d.xmat[first].reshape(3, 3).T @ d.xmat[body].reshape(3, 3)).ravel()
    return rows


def _expected_local_rest(env, d: mujoco.MjData) -> np.ndarray:
    """local_frame="rest" (the reference's grasping envs as they run): angle and velocity now,
    the pose module-relative at the home keyframe, whatever the state."""
    home = mujoco.MjData(env.model)
    mujoco.mj_resetDataKeyframe(env.model, home, env.model.key("home").id)
    mujoco.mj_kinematics(env.model, home)
    rows = _expected_local_module_relative(env, d)
    rows[:, 2:] = _expected_local_module_relative(env, home)[:, 2:]
    return rows


EXPECTED_LOCAL = {
    "module": _expected_local_module,
    "module-relative": _expected_local_module_relative,
    "root": _expected_local_root,
    "rest": _expected_local_rest,
}
FRAMES = list(EXPECTED_LOCAL)


@pytest.mark.parametrize("frame", FRAMES)
@pytest.mark.parametrize(
    ("robot", "task"), [("centipede-6", "locomotion-frozen"), ("hybrid-6", "locomotion-gap")]
)
def test_locomotion_observation_and_reward(robot, task, frame):
    env, before, after, action, obs, info = _stepped(robot, task, local_frame=frame)
    st, c, root = env.observation_structure, env.config, env.idx.root_body
    dof = env.task.root_dof
    for i, d in enumerate(after):
        r = d.xmat[root].reshape(3, 3)
        global_part = [
            *r.ravel(),
            *(r.T @ d.qvel[dof : dof + 3]),
            *d.qvel[dof + 3 : dof + 6],
            d.xpos[root, 2],
        ]
        np.testing.assert_allclose(obs[i, st.global_slice], global_part, rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(
            obs[i, st.local_index], EXPECTED_LOCAL[frame](env, d), rtol=1e-6, atol=1e-6
        )
        terms = {k: v[i] for k, v in info["reward_terms"].items()}
        dt = env.model.opt.timestep * c.frame_skip
        velocity = (d.xpos[root, 0] - before[i].xpos[root, 0]) / dt
        assert terms["forward_velocity"] == pytest.approx(c.forward_weight * velocity, rel=1e-9)
        assert terms["forward_alignment"] == pytest.approx(c.orientation_weight * r[0, 0])
        assert terms["upright"] == pytest.approx(c.orientation_weight * r[2, 2])
        assert terms["action_penalty"] == pytest.approx(-c.action_weight * np.mean(action[i] ** 2))
        lo, hi = env.model.actuator_ctrlrange[env.idx.actuator].T
        np.testing.assert_allclose(d.ctrl[env.idx.actuator], (lo + hi) / 2 + (hi - lo) / 2 * action[i])


@pytest.mark.parametrize("frame", FRAMES)
def test_grasp_observation_and_reward(frame):
    env, _, after, action, obs, info = _stepped("claw-4", "grasp-cube", local_frame=frame)
    st, c, task = env.observation_structure, env.config, env.task
    for i, d in enumerate(after):
        velocity = np.zeros(6)  # [angular, linear] at the palm's origin, world frame
        mujoco.mj_objectVelocity(env.model, d, mujoco.mjtObj.mjOBJ_BODY, task.palm, velocity, 0)
        palm, obj = d.xpos[task.palm], d.xpos[task.object]
        dof = task.object_dof
        global_part = [*palm, *d.xmat[task.palm], *velocity[3:], *obj, *d.qvel[dof : dof + 3], *(obj - palm)]
        np.testing.assert_allclose(obs[i, st.global_slice], global_part, rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(
            obs[i, st.local_index], EXPECTED_LOCAL[frame](env, d), rtol=1e-6, atol=1e-6
        )
        terms = {k: v[i] for k, v in info["reward_terms"].items()}
        reach = np.linalg.norm(d.geom_xpos[task.tip_geoms] - obj, axis=1).mean()
        lift = np.clip((obj[2] - task.rest_z) / c.target_lift, 0, 1)
        assert terms["reach"] == pytest.approx(-c.reach_weight * reach)
        assert terms["lift"] == pytest.approx(c.lift_weight * lift)
        assert terms["action_penalty"] == pytest.approx(-c.action_weight * np.mean(action[i] ** 2))
        assert info["success"][i] == (obj[2] > task.rest_z + c.target_lift)


def test_module_frame_is_the_default_and_reads_the_module_pose():
    """The default local part, checked on a plain MjData stepped from env 0's state: the world
    rotation of the joint's body, and p_first - p_body (0 for each module's first joint)."""
    env, _, after, _, obs, _ = _stepped("centipede-6", "locomotion-frozen")
    assert env.options.local_frame == "module"
    d = mujoco.MjData(env.model)
    d.qpos[:], d.qvel[:] = after[0].qpos, after[0].qvel
    mujoco.mj_forward(env.model, d)
    local = obs[0, env.observation_structure.local_index]
    first = _first_bodies(env)
    for j, name in enumerate(env.robot.partition.joints):
        body = env.model.joint(name).bodyid[0]
        np.testing.assert_allclose(local[j, 2:11], d.xmat[body], atol=1e-6)
        np.testing.assert_allclose(local[j, 11:14], d.xpos[first[j]] - d.xpos[body], atol=1e-6)
    starts = np.cumsum([0] + [len(m.joints) for m in env.robot.partition.modules])[:-1]
    assert np.all(local[starts, 11:14] == 0)
    knees = [j for j, name in enumerate(env.robot.partition.joints) if name.endswith("/knee")]
    assert np.linalg.norm(local[knees, 11:14], axis=1).min() > 0.05  # the shin sits a thigh away


def test_module_frame_is_the_same_for_modules_in_the_same_pose():
    """At home (every joint at 0), all left legs stand in the same pose: their local parts are
    equal in the module frame, not in the root frame (each leg sits elsewhere along the body),
    and moving the whole robot changes nothing."""
    task = LocomotionTask(name="still", reset_noise=0.0)
    local = {}
    for frame in ("module", "root"):
        env = make_env(built("centipede-6"), task, num_envs=2, seed=0, local_frame=frame)
        env.reset()
        env.sim.qpos[1, :3] += (1.5, -0.7, 0.0)  # env 1: the same pose, elsewhere
        env.batch.forward()
        obs = env._observe()
        np.testing.assert_allclose(obs[1], obs[0], atol=1e-6)
        parts = obs[0, env.observation_structure.local_index]
        local[frame] = [
            parts[list(s.joint_ids)]
            for s in env.observation_structure.modules
            if s.name.endswith("/left_leg")
        ]
    assert len(local["module"]) == 3
    for other in local["module"][1:]:
        np.testing.assert_allclose(other, local["module"][0], atol=1e-6)
    assert not np.allclose(local["root"][1], local["root"][0], atol=1e-3)


def _finger_rotations(robot: str, frame: str) -> list[np.ndarray]:
    """At home (every joint at 0), each finger module's rotation entries, [joints, 9]."""
    task = GraspTask(name="still", reset_noise=0.0)
    env = make_env(built(robot), task, num_envs=1, seed=0, local_frame=frame)
    env.reset()
    parts = env._observe()[0, env.observation_structure.local_index]
    fingers = [m for m in env.robot.partition.modules if m.kind == "finger"]
    slices = {s.name: s for s in env.observation_structure.modules}
    return [parts[list(slices[m.name].joint_ids), 2:11] for m in fingers]


def test_module_relative_frame_reads_a_finger_the_same_wherever_it_is_mounted():
    """The claws' fingers sit around the palm at different angles (90 degrees apart on claw-4,
    72 on claw-5). In the module-relative frame every finger at home reads the same rotations
    on both claws (the first joint's own body: the identity), so modules imitated on claw-4 see
    on claw-5 what they learned on; in the world frame (module) they differ by the mounting."""
    relative = _finger_rotations("claw-4", "module-relative") + _finger_rotations("claw-5", "module-relative")
    assert len(relative) == 9
    np.testing.assert_allclose(relative[0][0], np.eye(3).ravel(), atol=1e-9)
    for other in relative[1:]:
        np.testing.assert_allclose(other, relative[0], atol=1e-9)
    world = _finger_rotations("claw-5", "module")
    assert not np.allclose(world[1], world[0], atol=1e-3)


def test_non_finite_state_zeroes_reward_and_terminates():
    env = make_env(built("centipede-6"), num_envs=2, seed=0)
    env.reset()
    _, reward, terminated, _, _ = env.step(np.zeros((2, env.act_dim)))
    assert not terminated.any()
    env.batch.state[1, -1] = np.nan  # the last entry of env 1's state vector, which MuJoCo keeps
    _, reward, terminated, _, info = env.step(np.zeros((2, env.act_dim)))
    assert terminated[1] and not terminated[0]
    assert reward[1] == 0 and all(v[1] == 0 for v in info["reward_terms"].values())


def test_relative_grasp_actions_move_the_targets_from_the_current_angles():
    """The default grasp mapping (the MeMo reference's): ctrl = clip(q + 0.12 * a, joint range),
    q the joint's angle (or the lift's position) when the step starts."""
    n = 3
    env = make_env(built("claw-4"), "grasp-cube", num_envs=n, seed=2)
    assert (env.config.action_mode, env.config.relative_scale) == ("relative", 0.12)
    env.reset()
    rng = np.random.default_rng(0)
    for _ in range(3):
        env.step(rng.uniform(-1, 1, (n, env.act_dim)))
    act, qadr, m = env.idx.actuator, env.idx.joint_qpos, env.act_dim
    lo, hi = env.model.actuator_ctrlrange[act].T
    np.testing.assert_array_equal(
        env.model.jnt_range[env.model.actuator_trnid[act, 0]], np.stack([lo, hi], 1)
    )
    base = env.robot.partition.joints.index("finger0/base")
    env.sim.qpos[1, qadr[base]] = hi[base] - 0.05  # +0.12 from here passes the range's end
    env.batch.forward()
    q = env.sim.qpos[:, qadr].copy()
    action = np.stack([np.zeros(m), np.full(m, 1.5), rng.uniform(-1.5, 1.5, m)])  # env 1, 2: clipped
    env.step(action)
    ctrl = env.sim.ctrl[:, act]
    np.testing.assert_array_equal(ctrl[0], np.clip(q[0], lo, hi))  # 0: hold where it is
    np.testing.assert_allclose(ctrl[1], np.clip(q[1] + 0.12, lo, hi), rtol=0, atol=1e-15)
    assert ctrl[1, base] == hi[base] and (ctrl[1] > q[1]).all()
    np.testing.assert_allclose(ctrl[2], np.clip(q[2] + 0.12 * np.clip(action[2], -1, 1), lo, hi), atol=1e-15)


@pytest.mark.parametrize("robot", ["claw-4", "claw-4-torque"])
def test_absolute_grasp_actions_map_linearly_onto_the_ctrlrange(robot):
    """action_mode: absolute is the mapping every claw had before: a -> mid + half * a. On the
    torque claw (ctrlrange [-1, 1]) that is ctrl = a; on the servo claw a joint-range target."""
    claw = torque_claw() if robot == "claw-4-torque" else built(robot)
    env = make_env(claw, GraspTask(name="abs", action_mode="absolute"), num_envs=2, seed=0)
    env.reset()
    action = np.random.default_rng(1).uniform(-1.5, 1.5, (2, env.act_dim))
    env.step(action)
    a = np.clip(action, -1, 1)
    lo, hi = env.model.actuator_ctrlrange[env.idx.actuator].T
    np.testing.assert_allclose(env.sim.ctrl[:, env.idx.actuator], (lo + hi) / 2 + (hi - lo) / 2 * a)
    if robot == "claw-4-torque":
        np.testing.assert_array_equal(env.sim.ctrl[:, env.idx.actuator], a)
