"""BatchedEnv.get_state / set_state: a restored env continues bit for bit."""

import numpy as np
import pytest
from _envs_common import built

from morphogen.envs import make_env
from morphogen.tasks.config import GraspTask, LocomotionTask

SHORT_WALK = LocomotionTask(name="short", terrain="ridged", episode_steps=6)  # resets mid-run
SHORT_GRASP = GraspTask(name="short-grasp", object="cube", episode_steps=5)


def _step_all(env, actions):
    """Every output of env.step for each action, copied (obs arrays are reused)."""
    out = []
    for a in actions:
        obs, reward, term, trunc, info = env.step(a)
        final = info.get("final_obs")
        terms = {k: v.copy() for k, v in info["reward_terms"].items()}
        out.append((obs.copy(), reward.copy(), term.copy(), trunc.copy(), terms, final))
    return out


def _assert_bitwise(a, b):
    for x, y in zip(a, b, strict=True):
        for u, v in zip(x[:4], y[:4], strict=True):
            np.testing.assert_array_equal(u, v)
        assert x[4].keys() == y[4].keys()
        for k in x[4]:
            np.testing.assert_array_equal(x[4][k], y[4][k])
        assert (x[5] is None) == (y[5] is None)
        if x[5] is not None:
            np.testing.assert_array_equal(x[5], y[5])


@pytest.mark.parametrize(
    "robot, task, stop",
    [
        ("centipede-6", SHORT_WALK, 3),  # mid-episode
        ("centipede-6", SHORT_WALK, 6),  # right after the step that auto-reset every env
        ("claw-4", SHORT_GRASP, 5),
    ],
)
def test_restored_env_continues_bitwise(robot, task, stop):
    n, opts = 3, {"obs_noise_std": 0.05}
    rng = np.random.default_rng(0)
    env = make_env(built(robot), task, num_envs=n, seed=4, **opts)
    actions = rng.uniform(-1, 1, (stop + 14, n, env.act_dim))
    env.reset()
    _step_all(env, actions[:stop])
    state = env.get_state()
    expected = _step_all(env, actions[stop:])

    # Another seed and another thread count: everything must come from the state.
    other = make_env(built(robot), task, num_envs=n, seed=99, nthread=1, **opts)
    other.reset()
    other.set_state(state)
    got = _step_all(other, actions[stop:])
    _assert_bitwise(expected, got)
    assert any(x[5] is not None for x in got), "the continuation must cross an auto-reset"


def test_state_survives_a_round_trip_through_torch_save(tmp_path):
    torch = pytest.importorskip("torch")
    env = make_env(built("centipede-4"), SHORT_WALK, num_envs=2, seed=1, obs_noise_std=0.1)
    env.reset()
    env.step(np.zeros((2, env.act_dim)))
    torch.save(env.get_state(), tmp_path / "s.pt")
    state = torch.load(tmp_path / "s.pt", weights_only=False)
    a = env.step(np.full((2, env.act_dim), 0.3))[0]
    env.set_state(state)
    b = env.step(np.full((2, env.act_dim), 0.3))[0]
    np.testing.assert_array_equal(a, b)


def test_state_of_another_env_is_refused():
    a = make_env(built("centipede-4"), num_envs=2)
    b = make_env(built("centipede-6"), num_envs=2)
    with pytest.raises(ValueError, match="does not fit"):
        b.set_state(a.get_state())
    with pytest.raises(ValueError, match="does not fit"):
        make_env(built("centipede-4"), num_envs=3).set_state(a.get_state())
