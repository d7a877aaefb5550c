"""The compiled step kernels against plain MuJoCo and numpy, one env's MjData at a time.

The kernels are the only implementation of the observations and rewards, so these oracles are
written independently here: matrix products of MjData fields and MuJoCo's own
`mj_objectVelocity`, not a second copy of the kernels' loops.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from _envs_common import built

from morphogen.envs import make_env


def _stepped(robot: str, task: str, n: int = 3, steps: int = 5):
    """An env after `steps` random steps, its MjData per env before and after the last one."""
    env = make_env(built(robot), task, num_envs=n, seed=2)
    env.reset()
    rng = np.random.default_rng(0)
    for _ in range(steps - 1):
        env.step(rng.uniform(-1, 1, (n, env.act_dim)))
    before = [env.batch.get_data(i) for i in range(n)]
    action = rng.uniform(-1.5, 1.5, (n, env.act_dim))  # beyond [-1, 1]: the env clips
    obs, _, terminated, _, info = env.step(action)
    assert not terminated.any() and "final_obs" not in info, "pick steps that end no episode"
    return env, before, [env.batch.get_data(i) for i in range(n)], np.clip(action, -1, 1), obs, info


def _expected_local(env, d: mujoco.MjData) -> np.ndarray:
    rows = []
    root = env.idx.root_body
    r_root = d.xmat[root].reshape(3, 3)
    for j, body in enumerate(env.idx.joint_body):
        rel_rot = r_root.T @ d.xmat[body].reshape(3, 3)
        rel_pos = r_root.T @ (d.xpos[body] - d.xpos[root])
        rows.append([d.qpos[env.idx.joint_qpos[j]], d.qvel[env.idx.joint_dof[j]], *rel_rot.ravel(), *rel_pos])
    return np.array(rows)


@pytest.mark.parametrize(
    ("robot", "task"), [("centipede-6", "locomotion-frozen"), ("hybrid-6", "locomotion-gap")]
)
def test_locomotion_observation_and_reward(robot, task):
    env, before, after, action, obs, info = _stepped(robot, task)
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
        np.testing.assert_allclose(obs[i, st.local_index], _expected_local(env, d), rtol=1e-6, atol=1e-6)
        terms = {k: v[i] for k, v in info["reward_terms"].items()}
        dt = env.model.opt.timestep * c.frame_skip
        velocity = (d.xpos[root, 0] - before[i].xpos[root, 0]) / dt
        assert terms["forward_velocity"] == pytest.approx(c.forward_weight * velocity, rel=1e-9)
        assert terms["forward_alignment"] == pytest.approx(c.orientation_weight * r[0, 0])
        assert terms["upright"] == pytest.approx(c.orientation_weight * r[2, 2])
        assert terms["action_penalty"] == pytest.approx(-c.action_weight * np.mean(action[i] ** 2))
        lo, hi = env.model.actuator_ctrlrange[env.idx.actuator].T
        np.testing.assert_allclose(d.ctrl[env.idx.actuator], (lo + hi) / 2 + (hi - lo) / 2 * action[i])


def test_grasp_observation_and_reward():
    env, _, after, action, obs, info = _stepped("claw-4", "grasp-cube")
    st, c, task = env.observation_structure, env.config, env.task
    for i, d in enumerate(after):
        velocity = np.zeros(6)  # [angular, linear] at the palm's origin, world frame
        mujoco.mj_objectVelocity(env.model, d, mujoco.mjtObj.mjOBJ_BODY, task.palm, velocity, 0)
        palm, obj = d.xpos[task.palm], d.xpos[task.object]
        dof = task.object_dof
        global_part = [*palm, *d.xmat[task.palm], *velocity[3:], *obj, *d.qvel[dof : dof + 3], *(obj - palm)]
        np.testing.assert_allclose(obs[i, st.global_slice], global_part, rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(obs[i, st.local_index], _expected_local(env, d), rtol=1e-6, atol=1e-6)
        terms = {k: v[i] for k, v in info["reward_terms"].items()}
        reach = np.linalg.norm(d.geom_xpos[task.tip_geoms] - obj, axis=1).mean()
        lift = np.clip((obj[2] - task.rest_z) / c.target_lift, 0, 1)
        assert terms["reach"] == pytest.approx(-c.reach_weight * reach)
        assert terms["lift"] == pytest.approx(c.lift_weight * lift)
        assert terms["action_penalty"] == pytest.approx(-c.action_weight * np.mean(action[i] ** 2))
        assert info["success"][i] == (obj[2] > task.rest_z + c.target_lift)


def test_non_finite_state_zeroes_reward_and_terminates():
    env = make_env(built("centipede-6"), num_envs=2, seed=0)
    env.reset()
    _, reward, terminated, _, _ = env.step(np.zeros((2, env.act_dim)))
    assert not terminated.any()
    env.batch.state[1, -1] = np.nan  # the last entry of env 1's state vector, which MuJoCo keeps
    _, reward, terminated, _, info = env.step(np.zeros((2, env.act_dim)))
    assert terminated[1] and not terminated[0]
    assert reward[1] == 0 and all(v[1] == 0 for v in info["reward_terms"].values())
