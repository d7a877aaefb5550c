"""A batched env: N copies of one scene stepped together by `mujoco.batch.Batch`.

Physics runs on `nthread` C threads (the GIL is released); observations and rewards are built
with vectorised numpy from the batch's bound [N, ...] arrays, so Python cost is per batch, not
per env. Finished envs reset automatically. Env i draws its reset and observation noise from
its own `np.random.default_rng(seed + i)`, so it replays exactly like a single env seeded
`seed + i` (gymnasium's vector-env convention).

Observation: `[global part | joint 0 local part | ...]`, joints in partition order, described by
`observation_structure`. Local part per joint (14): angle, velocity, the joint's body rotation
relative to the root (9, row-major) and position relative to the root in the root frame (3).
Actions: [N, n_actuators] in [-1, 1], partition order, mapped linearly onto each ctrlrange.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import mujoco.batch
import numpy as np

from morphogen.build.assemble import BuiltRobot
from morphogen.envs.options import EnvOptions, apply_to_model, broken_actuators
from morphogen.envs.structure import ObservationStructure
from morphogen.tasks import Grasp, Locomotion, get_task

LOCAL_FIELDS = (("angle", 1), ("velocity", 1), ("body_rotation", 9), ("body_position", 3))
LOCAL_DIM = sum(n for _, n in LOCAL_FIELDS)
_BOUND = ("qpos", "qvel", "ctrl", "xpos", "xmat")
_BOUND_GRASP = ("cvel", "subtree_com", "geom_xpos")
SLIDE_NOISE_SCALE = 0.1  # reset noise on slide joints is r * 0.1 m (r is in rad for hinges)


class _Arrays:
    """Named live [N, ...] views of the batch's MjData fields (read by the tasks)."""

    def __init__(self, batch: mujoco.batch.Batch, names: tuple[str, ...]):
        for name in names:
            setattr(self, name, batch.bind(name))


def _load_robot(robot: str | Path | BuiltRobot) -> BuiltRobot:
    if isinstance(robot, BuiltRobot):
        return robot
    from morphogen import build_file  # late: morphogen/__init__ imports this module

    return build_file(robot)


class BatchedEnv:
    """N envs of one robot and task. See the module docstring for obs/action layout."""

    def __init__(
        self,
        robot: BuiltRobot,
        task,
        num_envs: int = 16,
        seed: int = 0,
        options: EnvOptions = EnvOptions(),
        nthread: int = 2,
        autoreset: bool = True,
    ):
        self.robot, self.config, self.options = robot, task, options
        self.num_envs, self.autoreset = num_envs, autoreset
        task_cls = Locomotion if task.kind == "locomotion" else Grasp
        task_cls.check_robot(robot)
        self.model = task_cls.scene_spec(task, robot).compile()
        self.idx = robot.partition.indices(self.model)
        self._broken = broken_actuators(options, robot.partition.joints)
        apply_to_model(self.model, options, self.idx.actuator, self._broken)
        self.task = task_cls(task, robot, self.model)
        self.batch = mujoco.batch.Batch(self.model, num_envs, nthread=min(nthread, num_envs), persistent=True)
        self.sim = _Arrays(self.batch, _BOUND + (_BOUND_GRASP if task.kind == "grasp" else ()))
        self._init_action_map()
        self.observation_structure = ObservationStructure.from_partition(
            robot.partition,
            self.task.global_dim,
            LOCAL_DIM,
            global_fields=self.task.global_fields,
            local_fields=LOCAL_FIELDS,
        )
        self.obs_dim, self.act_dim = self.observation_structure.size, len(self.idx.actuator)
        self.home = self.model.key("home").id
        slide = self.model.jnt_type[self.model.dof_jntid[self.idx.joint_dof]] == mujoco.mjtJoint.mjJNT_SLIDE
        self._noise_scale = np.where(slide, SLIDE_NOISE_SCALE, 1.0) * task.reset_noise
        self.steps = np.zeros(num_envs, dtype=np.int64)
        self.task_control_dt = self.model.opt.timestep * task.frame_skip  # s per env step
        self._init_obs_buffers()
        self._seed(seed)

    # -- setup ---------------------------------------------------------------------------------
    def _init_action_map(self) -> None:
        lo, hi = self.model.actuator_ctrlrange[self.idx.actuator].T
        self._ctrl_mid = (lo + hi) / 2
        self._ctrl_half = (hi - lo) / 2 * self.options.ctrl_limit
        self._ctrl_half[self._broken] = 0.0
        self._ctrl_mid[self._broken] = 0.0

    def _init_obs_buffers(self) -> None:
        # _observe writes every part into one float64 buffer through these views, so a step
        # costs a few numpy calls without temporaries (Python time here idles both physics
        # threads). `.shape =` raises rather than silently copying if a view can't be made.
        n, g, joints = self.num_envs, self.task.global_dim, len(self.idx.joint_body)
        self._obs64 = np.zeros((n, self.obs_dim))
        local = self._obs64[:, g:].reshape(n, joints, LOCAL_DIM)
        self._global_out = self._obs64[:, :g]
        self._angle, self._vel = local[:, :, 0], local[:, :, 1]
        self._rel_rot = local[:, :, 2:11]
        self._rel_rot.shape = (n, joints, 3, 3)
        self._rel_pos = local[:, :, 11:14]
        self._delta = np.empty((n, joints, 3))
        # Row (j, c), column k of the joint bodies' rotations transposed, as flat xmat indices:
        # one gather then one [3J, 3] @ [3, 3] product per env beats a broadcast 3x3 matmul.
        body9 = self.idx.joint_body[:, None, None] * 9
        self._rot_index = (body9 + np.arange(3)[None, None, :] * 3 + np.arange(3)[None, :, None]).reshape(
            -1, 3
        )

    def _seed(self, seed: int | None) -> None:
        if seed is None:
            seed = int(np.random.SeedSequence().generate_state(1)[0])
        self.seed_value = seed
        self.rngs = [np.random.default_rng(seed + i) for i in range(self.num_envs)]

    # -- API -----------------------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> np.ndarray:
        """Reset every env; obs float32 [N, obs_dim]."""
        if seed is not None:
            self._seed(seed)
        self._reset_envs(np.arange(self.num_envs))
        return self._observe()

    def step(self, actions: np.ndarray):
        """actions [N, act_dim] in [-1, 1] -> obs [N, obs_dim], reward [N], terminated [N],
        truncated [N], info. Envs that finish are reset; their last obs is info["final_obs"]."""
        action = np.clip(np.asarray(actions, dtype=np.float64).reshape(self.num_envs, self.act_dim), -1, 1)
        self.sim.ctrl[:, self.idx.actuator] = self._ctrl_mid + self._ctrl_half * action
        before = self.task.snapshot(self.sim)
        self.batch.step(nstep=self.config.frame_skip, stage=int(mujoco.mjtStage.mjSTAGE_VEL))
        self.steps += 1
        finite = np.isfinite(self.batch.state).all(axis=1)  # every state row: qpos, qvel, act, ...
        terms = self.task.reward_terms(self.sim, before, action)
        if not finite.all():
            terms = {k: np.where(finite, v, 0.0) for k, v in terms.items()}
        reward = sum(terms.values())
        terminated = self.task.terminated(self.sim) | ~finite
        truncated = (self.steps >= self.config.episode_steps) & ~terminated
        obs = self._observe()
        info = {"reward_terms": terms, "eval_return_term": reward - terms["action_penalty"]}
        success = self.task.success(self.sim)
        if success is not None:
            info["success"] = success
        done = terminated | truncated
        if self.autoreset and done.any():
            info["final_obs"], info["_final_obs"] = obs.copy(), done
            ids = np.flatnonzero(done)
            self._reset_envs(ids)
            obs[ids] = self._observe()[ids]
        return obs, reward, terminated, truncated, info

    def close(self) -> None:
        pass

    # -- exact resume ----------------------------------------------------------------------------
    def get_state(self) -> dict:
        """Everything that determines future trajectories, as plain numpy/python values.

        The batch's state rows are each env's full mjSTATE_INTEGRATION vector (time, qpos, qvel,
        act, warmstart, ctrl, applied forces, mocap, ...), so they, the step counters and the
        per-env generators are the whole state: `set_state` on an env of the same robot, task
        and options continues bit for bit.
        """
        return {
            "physics": np.array(self.batch.state, copy=True),
            "steps": self.steps.copy(),
            "rngs": [r.bit_generator.state for r in self.rngs],
            "seed": self.seed_value,
            "shape": (self.num_envs, self.batch.nstate, self.obs_dim, self.act_dim),
        }

    def set_state(self, state: dict) -> None:
        """Restore `get_state()`'s dict; ValueError if it came from an env of another shape."""
        shape = (self.num_envs, self.batch.nstate, self.obs_dim, self.act_dim)
        if tuple(state["shape"]) != shape:
            raise ValueError(f"env state of shape {tuple(state['shape'])} does not fit this env {shape}")
        self.batch.state[:] = state["physics"]
        self.steps[:] = state["steps"]
        self.seed_value = state["seed"]
        self.rngs = [np.random.default_rng(0) for _ in range(self.num_envs)]
        for rng, s in zip(self.rngs, state["rngs"], strict=True):
            rng.bit_generator.state = s
        # The derived fields (xpos, xmat, ...) the rewards and observations read must describe
        # the restored state: step() leaves them computed up to mjSTAGE_VEL, so do the same.
        self.batch.forward(stage=int(mujoco.mjtStage.mjSTAGE_VEL))

    # -- internals -----------------------------------------------------------------------------
    def _reset_envs(self, ids: np.ndarray) -> None:
        """Home keyframe + seeded joint-angle noise for envs `ids`, then forward kinematics."""
        self.batch.reset(ids, keyframe=self.home, stage=int(mujoco.mjtStage.mjSTAGE_NONE))
        for i in ids:
            noise = self.rngs[i].uniform(-1.0, 1.0, len(self._noise_scale)) * self._noise_scale
            self.sim.qpos[i, self.idx.joint_qpos] += noise
        self.batch.forward(ids)
        self.steps[ids] = 0

    def _observe(self) -> np.ndarray:
        """float32 [N, obs_dim]: global part then each joint's 14-dim local part."""
        sim, idx = self.sim, self.idx
        n = self.num_envs
        root_rot = sim.xmat[:, idx.root_body].reshape(n, 3, 3)  # R_root (a view)
        # (R_root^T R_body)^T = R_body^T R_root for all joints at once, transposed back on copy
        rot_t = sim.xmat.reshape(n, -1)[:, self._rot_index] @ root_rot  # [N, (joint, col), row]
        self._rel_rot[:] = rot_t.reshape(n, -1, 3, 3).transpose(0, 1, 3, 2)
        # R_root^T (p_body - p_root), as the row vector (p_body - p_root) R_root
        np.subtract(sim.xpos[:, idx.joint_body], sim.xpos[:, idx.root_body, None], out=self._delta)
        np.matmul(self._delta, root_rot, out=self._rel_pos)
        self._angle[:] = sim.qpos[:, idx.joint_qpos]
        if not self.options.drop_joint_velocities:  # else the buffer's zeros stay
            self._vel[:] = sim.qvel[:, idx.joint_dof]
        self._global_out[:] = self.task.global_obs(sim)
        if self.options.obs_noise_std > 0:
            noise = np.stack([r.standard_normal(self.obs_dim) for r in self.rngs])
            return (self._obs64 + self.options.obs_noise_std * noise).astype(np.float32)
        return self._obs64.astype(np.float32)


def make_env(
    robot: str | Path | BuiltRobot,
    task="locomotion-frozen",
    num_envs: int = 16,
    seed: int = 0,
    nthread: int = 2,
    autoreset: bool = True,
    **options,
) -> BatchedEnv:
    """A BatchedEnv of `robot` (YAML path or BuiltRobot) on `task` (name, YAML path or config).

    options: EnvOptions fields (obs_noise_std, drop_joint_velocities, actuator_strength,
    ctrl_limit, broken_joints). Raises ValueError for an unknown task or one the robot can't do.
    """
    return BatchedEnv(
        _load_robot(robot),
        get_task(task),
        num_envs=num_envs,
        seed=seed,
        options=EnvOptions.from_kwargs(options),
        nthread=nthread,
        autoreset=autoreset,
    )
