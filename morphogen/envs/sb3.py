"""A stable-baselines3 `VecEnv` over the batched env: SB3's trainers on N envs stepped together.

    from morphogen.envs.sb3 import make_sb3_vec_env
    venv = make_sb3_vec_env("robots/centipede-12.yaml", task="locomotion-frozen", num_envs=8, seed=0)
    stable_baselines3.PPO("MlpPolicy", venv).learn(100_000)

`make_vec_env` of the Gymnasium env (morphogen/Locomotion-v0) is SB3's usual path: N single
envs, each its own `BatchedEnv(num_envs=1, nthread=1)`, stepped one after the other in Python.
This adapter hands SB3 one `BatchedEnv(num_envs=N)` instead: the same physics, observations,
rewards and actions (the spaces are the Gymnasium env's: observations `Box(-inf, inf,
(obs_dim,), float32)`, actions `Box(-1, 1, (act_dim,), float32)`, mapped onto the actuators by
the batched env exactly as the Gymnasium env's are), stepped in one call on `nthread` physics
threads. What SB3's `DummyVecEnv(Monitor(env))` would hand its trainer, this hands it too:

- `dones = terminated | truncated`; finished envs are reset by the batched env (autoreset), the
  observation returned for them is the new episode's first;
- per-env info dicts: `TimeLimit.truncated` (truncated and not terminated, SB3's bootstrap
  condition), and for finished envs `terminal_observation` (the batched env's final
  observation) and `episode` = {"r": return, "l": length, "t": seconds since this VecEnv was
  made}, rounded as SB3's `Monitor` writes them (what `ep_info_buffer`, i.e. the rollout/ep_rew_mean
  log, reads); grasp tasks also give `is_success` (the task's success flag at that step);
- `seed(s)` then `reset()` seeds env i with s + i, as SB3 seeds the envs of a `DummyVecEnv` and
  as the batched env seeds its envs (so env i replays like Gymnasium env seeded s + i).

The reward terms of the batched env's info are not copied into the N info dicts (a dict per env
per step); the last step's whole info is `venv.last_info`. stable-baselines3 is a dev dependency:
it is imported when the first adapter is made, not when this module is.
"""

from __future__ import annotations

import functools
import time
from typing import Any

import numpy as np

from morphogen.envs.batched import BatchedEnv, make_env


def make_sb3_vec_env(
    robot, task: str = "locomotion-frozen", num_envs: int = 8, seed: int = 0, nthread: int = 2, **options
):
    """A `BatchedVecEnv` over `make_env(robot, task, num_envs, seed, nthread, **options)`.

    robot: YAML path or BuiltRobot; options: EnvOptions fields (see `make_env`)."""
    env = make_env(robot, task=task, num_envs=num_envs, seed=seed, nthread=nthread, autoreset=True, **options)
    return batched_vec_env_class()(env)


def __getattr__(name: str):
    # `from morphogen.envs.sb3 import BatchedVecEnv` builds the class (importing SB3) on demand.
    if name == "BatchedVecEnv":
        return batched_vec_env_class()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@functools.cache
def batched_vec_env_class() -> type:
    """The `BatchedVecEnv` class, a subclass of SB3's VecEnv (defined on first use: SB3 is
    imported here)."""
    try:
        import gymnasium as gym
        from stable_baselines3.common.vec_env import VecEnv
    except ImportError as err:  # pragma: no cover - SB3 is installed with the dev extras
        raise ImportError(
            "morphogen.envs.sb3 needs stable-baselines3 (pip install 'morphogen-memo[dev]' "
            "or pip install stable-baselines3)"
        ) from err

    class BatchedVecEnv(VecEnv):
        """SB3's VecEnv API on one BatchedEnv (see the module docstring)."""

        def __init__(self, env: BatchedEnv):
            if not env.autoreset:
                raise ValueError(
                    "BatchedVecEnv needs a BatchedEnv with autoreset=True (SB3 never resets an env)"
                )
            self.env = env
            observation_space = gym.spaces.Box(-np.inf, np.inf, (env.obs_dim,), np.float32)
            action_space = gym.spaces.Box(-1.0, 1.0, (env.act_dim,), np.float32)
            super().__init__(env.num_envs, observation_space, action_space)
            self._grasp = env.config.kind == "grasp"
            self._actions: np.ndarray | None = None
            self._ep_return = np.zeros(env.num_envs)
            self._ep_len = np.zeros(env.num_envs, dtype=np.int64)
            self.t_start = time.time()  # Monitor's: episode "t" counts from here
            self.last_info: dict[str, Any] = {}

        # -- the stepping API ----------------------------------------------------------------
        def reset(self) -> np.ndarray:
            """Reset every env; seeded s + i after `seed(s)` (the seeds are used once, as SB3's)."""
            if any(self._options):
                raise NotImplementedError("BatchedVecEnv.reset takes no options (the batched env has none)")
            seed = self._seeds[0]
            if seed is not None and list(self._seeds) != [seed + i for i in range(self.num_envs)]:
                raise ValueError(
                    f"the batched env seeds env i with seed + i; got per-env seeds {self._seeds}"
                )
            obs = self.env.reset(seed=seed)
            self._reset_seeds()
            self._reset_options()
            self._ep_return[:], self._ep_len[:] = 0.0, 0
            self.reset_infos = [{} for _ in range(self.num_envs)]
            return obs

        def step_async(self, actions: np.ndarray) -> None:
            self._actions = np.asarray(actions)

        def step_wait(self):
            if self._actions is None:
                raise RuntimeError("step_wait() without step_async()")
            actions, self._actions = self._actions, None
            obs, reward, terminated, truncated, info = self.env.step(actions)
            self.last_info = info
            dones = terminated | truncated
            self._ep_return += reward
            self._ep_len += 1
            time_limit = truncated & ~terminated
            infos: list[dict[str, Any]] = [{"TimeLimit.truncated": bool(t)} for t in time_limit]
            if dones.any():
                final, now = info["final_obs"], time.time()
                for i in np.flatnonzero(dones):
                    infos[i]["terminal_observation"] = final[i]
                    infos[i]["episode"] = {
                        "r": round(float(self._ep_return[i]), 6),
                        "l": int(self._ep_len[i]),
                        "t": round(now - self.t_start, 6),
                    }
                    if self._grasp:
                        infos[i]["is_success"] = bool(info["success"][i])
                self._ep_return[dones], self._ep_len[dones] = 0.0, 0
            return obs, reward.astype(np.float32), dones, infos

        def close(self) -> None:
            self.env.close()

        # -- per-env attributes: there is one batched env, no per-env objects ----------------
        def get_attr(self, attr_name: str, indices=None) -> list[Any]:
            """Only `render_mode` (None: the adapter does not render), which VecEnv asks for; the
            N envs are rows of one BatchedEnv (`self.env`), not objects with attributes."""
            n = len(self._indices(indices))
            if attr_name == "render_mode":
                return [None] * n
            raise AttributeError(
                f"BatchedVecEnv has no per-env attribute {attr_name!r}: its envs are rows of one "
                "BatchedEnv; read venv.env instead"
            )

        def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
            raise NotImplementedError(
                "BatchedVecEnv's envs are rows of one BatchedEnv, with no per-env attributes to set; "
                "change venv.env instead"
            )

        def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
            raise NotImplementedError(
                "BatchedVecEnv's envs are rows of one BatchedEnv, with no per-env methods to call; "
                "call venv.env's instead"
            )

        def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
            """False for every wrapper: no Gymnasium wrapper is involved (the `episode` infos are
            written by this adapter, Monitor's way, not by a Monitor)."""
            return [False] * len(self._indices(indices))

        def get_images(self):
            raise NotImplementedError("BatchedVecEnv does not render; use morphogen.envs.video")

        def _indices(self, indices) -> list[int]:
            if indices is None:
                return list(range(self.num_envs))
            if isinstance(indices, int):
                return [indices]
            return list(indices)

    BatchedVecEnv.__module__, BatchedVecEnv.__qualname__ = __name__, "BatchedVecEnv"
    return BatchedVecEnv
