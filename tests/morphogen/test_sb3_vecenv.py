"""morphogen.envs.sb3: the stable-baselines3 VecEnv over the batched env."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from _envs_common import built  # noqa: E402
from stable_baselines3 import PPO  # noqa: E402
from stable_baselines3.common.env_util import make_vec_env  # noqa: E402
from stable_baselines3.common.monitor import Monitor  # noqa: E402
from stable_baselines3.common.vec_env import VecCheckNan, VecEnv  # noqa: E402

from morphogen.envs import make_env  # noqa: E402
from morphogen.envs.sb3 import BatchedVecEnv, make_sb3_vec_env  # noqa: E402
from morphogen.tasks.config import TASKS  # noqa: E402

EPISODE = 10  # short episodes, so a few steps see resets
SHORT_WALK = TASKS["locomotion-frozen"].model_copy(update={"episode_steps": EPISODE})


def _pair(num_envs: int = 4, seed: int = 3, task=SHORT_WALK, robot: str = "centipede-6"):
    """The adapter and a plain batched env of the same robot, task and seed."""
    venv = make_sb3_vec_env(built(robot), task=task, num_envs=num_envs, seed=seed)
    return venv, make_env(built(robot), task=task, num_envs=num_envs, seed=seed)


def test_spaces_are_the_gymnasium_envs():
    venv = make_sb3_vec_env(built("centipede-6"), task=SHORT_WALK, num_envs=2)
    single = gym.make("morphogen/Locomotion-v0", robot=built("centipede-6"), task=SHORT_WALK)
    assert isinstance(venv, VecEnv) and isinstance(venv, BatchedVecEnv)
    assert venv.observation_space == single.observation_space
    assert venv.action_space == single.action_space
    assert venv.num_envs == 2


def test_steps_match_the_batched_env_with_terminal_observations():
    venv, env = _pair()
    checked = VecCheckNan(venv, raise_exception=True)  # SB3's own check of every obs/reward/action
    venv.seed(3)
    obs = checked.reset()
    assert np.array_equal(obs, env.reset(seed=3))
    rng = np.random.default_rng(0)
    ret, length, episodes = np.zeros(4), np.zeros(4, dtype=int), 0
    for _ in range(2 * EPISODE + 3):
        a = rng.uniform(-1.2, 1.2, (4, env.act_dim)).astype(np.float32)
        obs, reward, dones, infos = checked.step(a)
        obs2, reward2, term, trunc, info2 = env.step(a)
        assert obs.dtype == np.float32 and reward.dtype == np.float32 and dones.dtype == np.bool_
        assert np.array_equal(obs, obs2) and np.array_equal(reward, reward2.astype(np.float32))
        assert np.array_equal(dones, term | trunc)
        assert all(venv.observation_space.contains(o) for o in obs)
        ret += reward2
        length += 1
        for i, info in enumerate(infos):
            assert info["TimeLimit.truncated"] == bool(trunc[i] and not term[i])
            assert ("terminal_observation" in info) == bool(dones[i]) == ("episode" in info)
            if dones[i]:
                assert np.array_equal(info["terminal_observation"], info2["final_obs"][i])
                assert not np.array_equal(info["terminal_observation"], obs[i])  # obs[i] is the reset one
                assert info["episode"]["l"] == length[i] == EPISODE
                assert info["episode"]["r"] == pytest.approx(ret[i], abs=1e-5)
                assert info["episode"]["t"] >= 0
                ret[i], length[i] = 0, 0
                episodes += 1
    assert episodes == 8


def test_termination_is_not_a_time_limit():
    venv, _ = _pair(num_envs=2)
    venv.reset()
    venv.env.sim.qpos[0, 3:7] = [0.0, 1.0, 0.0, 0.0]  # env 0 upside down: it terminates
    obs, _, dones, infos = venv.step(np.zeros((2, venv.action_space.shape[0]), np.float32))
    assert dones.tolist() == [True, False]
    assert infos[0]["TimeLimit.truncated"] is False and infos[0]["episode"]["l"] == 1
    assert np.array_equal(infos[0]["terminal_observation"], venv.last_info["final_obs"][0])
    assert "terminal_observation" not in infos[1]


def test_seeding_matches_sb3s_usual_vec_env_of_the_gymnasium_env():
    venv = make_sb3_vec_env(built("centipede-6"), task=SHORT_WALK, num_envs=3, seed=0)
    usual = make_vec_env(
        "morphogen/Locomotion-v0", n_envs=3, env_kwargs={"robot": built("centipede-6"), "task": SHORT_WALK}
    )
    assert venv.seed(11) == usual.seed(11) == [11, 12, 13]
    assert np.array_equal(venv.reset(), usual.reset())
    a = np.random.default_rng(1).uniform(-1, 1, (3, venv.action_space.shape[0])).astype(np.float32)
    obs, reward, dones, _ = venv.step(a)
    obs_u, reward_u, dones_u, _ = usual.step(a)
    assert np.array_equal(obs, obs_u) and np.array_equal(reward, reward_u) and np.array_equal(dones, dones_u)


def test_grasp_episodes_report_success():
    task = TASKS["grasp-cube"].model_copy(update={"episode_steps": 3})
    venv = make_sb3_vec_env(built("claw-4"), task=task, num_envs=2)
    venv.reset()
    for _ in range(3):
        _, _, dones, infos = venv.step(np.zeros((2, venv.action_space.shape[0]), np.float32))
    assert dones.all() and all(isinstance(info["is_success"], bool) for info in infos)


def test_per_env_attribute_calls_say_what_they_cannot_do():
    venv = make_sb3_vec_env(built("centipede-6"), task=SHORT_WALK, num_envs=2)
    assert venv.get_attr("render_mode") == [None, None] and venv.render_mode is None
    assert venv.env_is_wrapped(Monitor) == [False, False] and venv.env_is_wrapped(Monitor, indices=1) == [
        False
    ]
    with pytest.raises(AttributeError, match="rows of one BatchedEnv"):
        venv.get_attr("model")
    assert not venv.has_attr("model")
    with pytest.raises(NotImplementedError, match="rows of one BatchedEnv"):
        venv.set_attr("x", 1)
    with pytest.raises(NotImplementedError, match="rows of one BatchedEnv"):
        venv.env_method("reset")
    venv.set_options({"a": 1})
    with pytest.raises(NotImplementedError, match="no options"):
        venv.reset()
    venv.close()


def test_sb3_ppo_learns_on_it():
    venv = make_sb3_vec_env(built("centipede-6"), task=SHORT_WALK, num_envs=8, seed=0)
    model = PPO("MlpPolicy", VecCheckNan(venv), n_steps=16, batch_size=64, n_epochs=2, seed=0, device="cpu")
    model.learn(2 * 8 * 16)
    assert model.num_timesteps == 256
    assert len(model.ep_info_buffer) == 8 * (256 // 8 // EPISODE)  # Monitor-style episode infos
    assert all(ep["l"] == EPISODE for ep in model.ep_info_buffer)
