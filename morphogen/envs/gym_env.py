"""Gymnasium single envs over the batched env (num_envs=1, no autoreset).

Registered on `import morphogen` as `morphogen/Locomotion-v0` and `morphogen/Grasp-v0`:

    gymnasium.make("morphogen/Locomotion-v0", robot="robots/centipede-6.yaml", task="locomotion-frozen")
"""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np

from morphogen.envs.batched import make_env

_DOC_OBS = """
    ## Observation space
    `Box(-inf, inf, (obs_dim,), float32)` = `[global part | joint 0 local | joint 1 local | ...]`,
    joints in partition order; `env.unwrapped.observation_structure` gives the slices.

    | part | entries | size |
    | --- | --- | --- |
    | global, walkers | root rotation matrix (row-major), root linear velocity (root frame), root angular velocity (root frame), root height z | 9 + 3 + 3 + 1 = 16 |
    | global, claws | palm position, palm rotation, palm linear velocity, object position, object linear velocity, object - palm (world frame) | 3 + 9 + 3 + 3 + 3 + 3 = 24 |
    | local, per joint | joint angle, joint velocity (0 with drop_joint_velocities), joint body pose; local_frame="module" (default): body rotation, world frame (9), first joint of its module's body minus this body, world frame (3); local_frame="module-relative": body rotation relative to that first body (9), the same position (3); local_frame="root": body rotation relative to root (9), body position relative to root, root frame (3); local_frame="rest": the "module-relative" pose at the home keyframe, constant (12) | 14 |

    ## Action space
    `Box(-1, 1, (n_actuators,), float32)`, one per actuator in partition order. Locomotion (and
    grasp tasks with `action_mode: absolute`): mapped linearly onto each actuator's ctrlrange
    (scaled by `ctrl_limit`). Grasp tasks (default `action_mode: relative`, the MeMo reference
    code's): each joint's position-servo target moves from its current position,
    clip(q + 0.12 * ctrl_limit * a, joint range) (0.12 = `relative_scale`, rad or m).
"""


class _MorphogenEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}
    _kind = ""
    _default_task = ""

    def __init__(
        self, robot, task=None, render_mode: str | None = None, width: int = 480, height: int = 360, **options
    ):
        self.env = make_env(
            robot, task or self._default_task, num_envs=1, nthread=1, autoreset=False, **options
        )
        if self.env.config.kind != self._kind:
            raise ValueError(f"{type(self).__name__} runs {self._kind} tasks; got {self.env.config.name!r}")
        self.observation_structure = self.env.observation_structure
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (self.env.obs_dim,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (self.env.act_dim,), np.float32)
        self.metadata = {**self.metadata, "render_fps": round(1 / self.env.task_control_dt)}
        self.render_mode, self._size = render_mode, (height, width)
        self._renderer, self._data = None, None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is None and not hasattr(self, "_seeded"):
            seed = int(self.np_random.integers(2**31))
        self._seeded = True
        return self.env.reset(seed=seed)[0], {}

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(np.asarray(action)[None])
        out = {
            "reward_terms": {k: float(v[0]) for k, v in info["reward_terms"].items()},
            "eval_return_term": float(info["eval_return_term"][0]),
        }
        if "success" in info:
            out["is_success"] = bool(info["success"][0])
        return obs[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]), out

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        model = self.env.model
        if self._renderer is None:
            self._renderer = mujoco.Renderer(model, *self._size)
        self._data = self.env.batch.get_data(0, self._data)
        mujoco.mj_forward(model, self._data)
        camera = "front" if self._kind == "grasp" else "track"
        self._renderer.update_scene(self._data, camera=camera)
        return self._renderer.render()

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


class LocomotionEnv(_MorphogenEnv):
    __doc__ = (
        """Walk along +x on flat, frozen (low-friction), ridged, gap or stepped terrain.

    `robot`: YAML path or BuiltRobot (a walker). `task`: locomotion-frozen (default),
    locomotion-flat, -ridged, -gap, -stepped, or a task YAML. Other kwargs: EnvOptions.
"""
        + _DOC_OBS
        + """
    ## Rewards (info["reward_terms"], summing to the reward)
    | term | value |
    | --- | --- |
    | forward_velocity | w_fwd (1.0) * root x displacement / control dt |
    | forward_alignment | w_orient (0.1) * root x-axis . world x |
    | upright | w_orient (0.1) * root z-axis . world z |
    | action_penalty | -w_act (0.7) * mean(action^2) |

    info["eval_return_term"] is the reward without the action penalty (the paper's curves).
    Terminates when the root's up axis z < 0 (flipped); truncates after 128 steps.
"""
    )
    _kind = "locomotion"
    _default_task = "locomotion-frozen"


class GraspEnv(_MorphogenEnv):
    __doc__ = (
        """Grasp a cube or sphere on the table and lift it 0.1 m.

    `robot`: YAML path or BuiltRobot (a claw). `task`: grasp-cube (default), grasp-sphere, or a
    task YAML. Other kwargs: EnvOptions.
"""
        + _DOC_OBS
        + """
    ## Rewards (info["reward_terms"], summing to the reward)
    | term | value |
    | --- | --- |
    | reach | -w_reach (1.0) * mean fingertip-object distance (m) |
    | lift | w_lift (2.0) * clip(object rise / target_lift, 0, 1) |
    | action_penalty | -w_act (0.01) * mean(action^2) |

    info["is_success"]: object centre above its rest height + target_lift (read it at episode
    end). Terminates when the object falls off the table; truncates after 100 steps.
"""
    )
    _kind = "grasp"
    _default_task = "grasp-cube"


def register() -> None:
    """Register the envs with Gymnasium (idempotent)."""
    for env_id, cls in (("morphogen/Locomotion-v0", "LocomotionEnv"), ("morphogen/Grasp-v0", "GraspEnv")):
        if env_id not in gym.registry:
            gym.register(env_id, entry_point=f"morphogen.envs.gym_env:{cls}")
