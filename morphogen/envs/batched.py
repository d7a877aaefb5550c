"""A batched env: N copies of one scene stepped together by `mujoco.batch.Batch`.

Physics runs on `nthread` C threads (the GIL is released); controls, observations and rewards
are read and written straight from the batch's bound [N, ...] arrays by compiled kernels
(`kernels.py`, the tasks' own), so a step's Python cost is a few calls per batch, not per env.
Finished envs reset automatically. A sim that blows up (MuJoCo's own check resets it mid-step)
gets no reward for that step and is terminated. Env i draws its reset and observation noise from
its own `np.random.default_rng(seed + i)`, so it replays exactly like a single env seeded
`seed + i` (gymnasium's vector-env convention).

Observation: `[global part | joint 0 local part | ...]`, joints in partition order, described by
`observation_structure`. Local part per joint (14): angle, velocity, then the pose of the body
the joint moves in the frame `EnvOptions.local_frame` names:
- "module" (default; the MeMo reference code's for locomotion): the body's world rotation (9,
  row-major, MuJoCo's xmat) and p_first - p_body in the world frame (3), p_first = the body of
  the first joint of the joint's module (so every module's first joint reads 0 there);
- "module-relative" (the reference's for grasping): the body's rotation relative to the body of
  its module's first joint (R_first^T R_body, 9), the same position (3);
- "root": rotation relative to the root (9, row-major) and position relative to the root in the
  root frame (3).
Actions: [N, n_actuators] in [-1, 1] (clipped), partition order. How they set the controls:
- locomotion tasks, and grasp tasks with `action_mode: absolute`: mapped linearly onto each
  actuator's ctrlrange, ctrl = mid + half * ctrl_limit * a;
- grasp tasks with `action_mode: relative` (the default; the MeMo reference code's): position
  targets relative to the current joint positions, ctrl = clip(q + relative_scale * ctrl_limit
  * a, ctrlrange), q read from the joint's qpos at the step's start. Every actuated joint must
  then have a position servo (ctrlrange = its joint range); the env raises ValueError otherwise.
A broken joint's actuator gets gear 0 and ctrl 0 in every mode: no effect.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import mujoco.batch
import numpy as np

from morphogen.build.assemble import BuiltRobot
from morphogen.envs import kernels
from morphogen.envs.options import (
    LOCAL_FRAMES,
    EnvOptions,
    apply_to_model,
    broken_actuators,
    position_servos,
)
from morphogen.envs.structure import ObservationStructure
from morphogen.tasks import Grasp, Locomotion, get_task

LOCAL_FIELDS = (("angle", 1), ("velocity", 1), ("body_rotation", 9), ("body_position", 3))
LOCAL_DIM = sum(n for _, n in LOCAL_FIELDS)
_BOUND = ("qpos", "qvel", "ctrl", "xpos", "xmat")
_BOUND_GRASP = ("cvel", "subtree_com", "geom_xpos")
_STAGE_VEL = int(mujoco.mjtStage.mjSTAGE_VEL)
_BAD_WARNINGS = np.array(
    [
        int(w)
        for w in (
            mujoco.mjtWarning.mjWARN_BADQPOS,
            mujoco.mjtWarning.mjWARN_BADQVEL,
            mujoco.mjtWarning.mjWARN_BADQACC,
        )
    ]
)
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
        self._frame = LOCAL_FRAMES.index(options.local_frame)  # kernels.FRAME_*
        self._broken = broken_actuators(options, robot.partition.joints)
        # Locomotion tasks have no action_mode: they keep the absolute mapping.
        self._relative = getattr(task, "action_mode", "absolute") == "relative"
        if self._relative:
            self._check_position_servos()
        apply_to_model(self.model, options, self.idx.actuator, self._broken)
        self.task = task_cls(task, robot, self.model)
        self._penalty_row = self.task.term_names.index("action_penalty")
        self.nthread = min(nthread, num_envs)  # physics threads
        self.batch = mujoco.batch.Batch(self.model, num_envs, nthread=self.nthread, persistent=True)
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
        self._rest_pose = self._pose_at_rest()
        slide = self.model.jnt_type[self.model.dof_jntid[self.idx.joint_dof]] == mujoco.mjtJoint.mjJNT_SLIDE
        # A reset adds uniform(-1, 1) * reset_noise_scale to each partition joint's qpos.
        self.reset_noise_scale = np.where(slide, SLIDE_NOISE_SCALE, 1.0) * task.reset_noise
        self.steps = np.zeros(num_envs, dtype=np.int64)
        self.task_control_dt = self.model.opt.timestep * task.frame_skip  # s per env step
        self._init_obs_buffers()
        self._seed(seed)

    # -- setup ---------------------------------------------------------------------------------
    def _check_position_servos(self) -> None:
        """Relative actions set position targets: ValueError unless every actuator k is a
        position servo on the partition's joint k (the joint whose qpos the target starts from)."""
        m, act = self.model, self.idx.actuator
        on_joint = m.actuator_trnid[act, 0] == m.dof_jntid[self.idx.joint_dof]
        bad = np.flatnonzero(~(position_servos(m, act) & on_joint))
        if not len(bad):
            return
        motor = (m.actuator_gaintype[act] == mujoco.mjtGain.mjGAIN_FIXED) & (
            m.actuator_biastype[act] == mujoco.mjtBias.mjBIAS_NONE
        )
        joints = self.robot.partition.joints
        found = ", ".join(f"{joints[k]} ({'motor' if motor[k] else 'not a position servo'})" for k in bad)
        raise ValueError(
            f"task {self.config.name!r} has action_mode 'relative' (position targets q + "
            f"{self.config.relative_scale} * a), which needs a position actuator on every joint, but "
            f"robot {self.robot.name!r} has other actuators on {found}; give the claw's joints "
            "`actuator: position` in its YAML, or use a task with action_mode: absolute"
        )

    def _init_action_map(self) -> None:
        lo, hi = self.model.actuator_ctrlrange[self.idx.actuator].T
        if self._relative:
            self._ctrl_lo, self._ctrl_hi = lo.copy(), hi.copy()
            self._step = np.full(len(lo), self.config.relative_scale * self.options.ctrl_limit)
            self._is_broken = np.zeros(len(lo), dtype=np.bool_)
            self._is_broken[self._broken] = True
            self._step[self._broken] = 0.0
            return
        self._ctrl_mid = (lo + hi) / 2
        self._ctrl_half = (hi - lo) / 2 * self.options.ctrl_limit
        self._ctrl_half[self._broken] = 0.0
        self._ctrl_mid[self._broken] = 0.0

    def _set_controls(self, action: np.ndarray) -> None:
        """The actions (clipped into self._action) onto the actuators' ctrl: see the module docstring."""
        sim, idx = self.sim, self.idx
        if self._relative:
            kernels.set_relative_controls(
                action, sim.qpos, sim.ctrl, idx.actuator, idx.joint_qpos, self._ctrl_lo, self._ctrl_hi,
                self._step, self._is_broken, self._action,
            )  # fmt: skip
        else:
            kernels.set_controls(
                action, sim.ctrl, idx.actuator, self._ctrl_mid, self._ctrl_half, self._action
            )

    def _init_obs_buffers(self) -> None:
        # The kernels write every part of the observation into one float64 buffer through these
        # views, and the clipped actions into _action, so a step allocates almost nothing.
        n, g, joints = self.num_envs, self.task.global_dim, len(self.idx.joint_body)
        self._obs64 = np.zeros((n, self.obs_dim))
        self._global_out = self._obs64[:, :g]
        self._local_out = self._obs64[:, g:].view()
        self._local_out.shape = (n, joints, LOCAL_DIM)  # raises rather than silently copying
        self._action = np.zeros((n, self.act_dim))
        self._warnings_seen = np.zeros(n, dtype=np.int64)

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
        action = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, self.act_dim)
        self._set_controls(action)
        before = self.task.snapshot(self.sim)
        self.batch.step(nstep=self.config.frame_skip, stage=_STAGE_VEL)
        terms, terminated, success = self.task.evaluate(self.sim, before, self._action, self._global_out)
        n = self.num_envs
        reward, eval_reward = np.empty(n), np.empty(n)
        truncated, done = np.empty(n, dtype=np.bool_), np.empty(n, dtype=np.bool_)
        finished = kernels.finish_step(
            self.batch.warning, _BAD_WARNINGS, self._warnings_seen, self.steps, self.config.episode_steps,
            terms, terminated, self._penalty_row, reward, eval_reward, truncated, done,
        )  # fmt: skip
        obs = self._observe(with_global=False)  # evaluate wrote the global part
        info = {
            "reward_terms": dict(zip(self.task.term_names, terms, strict=True)),
            "eval_return_term": eval_reward,
        }
        if success is not None:
            info["success"] = success
        if self.autoreset and finished:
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
        self.batch.forward(stage=_STAGE_VEL)
        self._warnings_seen[:] = kernels.warning_counts(self.batch.warning, _BAD_WARNINGS, slice(None))

    # -- internals -----------------------------------------------------------------------------
    def _reset_envs(self, ids: np.ndarray) -> None:
        """Home keyframe + seeded joint-angle noise for envs `ids`, then forward kinematics."""
        self.batch.reset(ids, keyframe=self.home, stage=int(mujoco.mjtStage.mjSTAGE_NONE))
        # Each env draws from its own generator (so env i replays like a single env seeded
        # seed + i); the draws are then added in one indexed write.
        noise = np.stack([self.rngs[i].uniform(-1.0, 1.0, len(self.reset_noise_scale)) for i in ids])
        self.sim.qpos[np.ix_(ids, self.idx.joint_qpos)] += noise * self.reset_noise_scale
        # Positions and velocities are all the observations read, and the next step continues
        # from these stages; the constraint solve of a full forward would be thrown away.
        self.batch.forward(ids, stage=_STAGE_VEL)
        self._warnings_seen[ids] = kernels.warning_counts(self.batch.warning, _BAD_WARNINGS, ids)
        self.steps[ids] = 0

    def _pose_at_rest(self) -> np.ndarray:
        """[n_joints, 12]: each joint's "module-relative" pose at the home keyframe, without reset
        noise (what local_frame "rest" observes every step)."""
        data, idx = mujoco.MjData(self.model), self.idx
        mujoco.mj_resetDataKeyframe(self.model, data, self.home)
        mujoco.mj_kinematics(self.model, data)
        joints = len(idx.joint_body)
        local = np.zeros((1, joints, LOCAL_DIM))
        kernels.joint_observations(
            data.qpos[None], data.qvel[None], data.xpos[None], data.xmat[None], idx.root_body, idx.joint_body,
            idx.module_first_body, idx.joint_qpos, idx.joint_dof, kernels.FRAME_MODULE_RELATIVE, False,
            np.zeros((joints, 12)), local,
        )  # fmt: skip
        return np.ascontiguousarray(local[0, :, 2:])

    def _observe(self, with_global: bool = True) -> np.ndarray:
        """float32 [N, obs_dim]: global part then each joint's 14-dim local part."""
        sim, idx = self.sim, self.idx
        if with_global:
            self.task.global_obs(sim, self._global_out)
        kernels.joint_observations(
            sim.qpos, sim.qvel, sim.xpos, sim.xmat, idx.root_body, idx.joint_body, idx.module_first_body,
            idx.joint_qpos, idx.joint_dof, self._frame, self.options.drop_joint_velocities,
            self._rest_pose, self._local_out,
        )  # fmt: skip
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
    ctrl_limit, broken_joints, local_frame). Raises ValueError for an unknown task or one the
    robot can't do.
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
