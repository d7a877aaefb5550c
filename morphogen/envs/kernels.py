"""Compiled per-step kernels of the batched env: controls in; joint observations and the
step's bookkeeping (instability, reward sum, truncation) out.

Why compiled: both physics threads wait while Python assembles a step's outputs, so every
microsecond here is lost physics throughput. The numpy version cost ~0.25 ms of Python per
step for 32 centipede-6 envs (~40 numpy calls); with these kernels the whole step's Python is
~0.1 ms, most of it reading what the physics threads just wrote from cold caches. That is what
lets the batched env run near the raw `mj_step` ceiling (benchmarks/env_speed.py). The tasks'
reward and global-observation kernels live beside their formulas in `morphogen/tasks/`.

Conventions: arrays are the batch's bound [N, ...] views (any strides); outputs are written in
place into caller-owned buffers, so a step allocates almost nothing. `cache=True` keeps the
compiled code on disk: the first env of a fresh install builds and compiles in ~1.5 s, later
processes load it.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def set_controls(action, ctrl, actuator, ctrl_mid, ctrl_half, clipped):
    """clipped[i] = clip(action[i], -1, 1); ctrl[i, actuator[k]] = mid[k] + half[k] * clipped[i, k]."""
    n, m = action.shape
    for i in range(n):
        for k in range(m):
            a = min(max(action[i, k], -1.0), 1.0)
            clipped[i, k] = a
            ctrl[i, actuator[k]] = ctrl_mid[k] + ctrl_half[k] * a


@njit(cache=True, nogil=True)
def set_relative_controls(action, qpos, ctrl, actuator, joint_qpos, ctrl_lo, ctrl_hi, step, broken, clipped):
    """Position targets relative to the current joint positions (the MeMo reference's grasping
    action): clipped[i] = clip(action[i], -1, 1);
    ctrl[i, actuator[k]] = clip(qpos[i, joint_qpos[k]] + step[k] * clipped[i, k], lo[k], hi[k]),
    or 0 where broken[k] (that actuator's gear is zeroed too, so it has no effect)."""
    n, m = action.shape
    for i in range(n):
        for k in range(m):
            a = min(max(action[i, k], -1.0), 1.0)
            clipped[i, k] = a
            if broken[k]:
                ctrl[i, actuator[k]] = 0.0
            else:
                target = qpos[i, joint_qpos[k]] + step[k] * a
                ctrl[i, actuator[k]] = min(max(target, ctrl_lo[k]), ctrl_hi[k])


# joint_observations' frames (EnvOptions.local_frame, by position in options.LOCAL_FRAMES)
FRAME_MODULE, FRAME_MODULE_RELATIVE, FRAME_ROOT, FRAME_REST = 0, 1, 2, 3


@njit(cache=True, nogil=True)
def joint_observations(
    qpos, qvel, xpos, xmat, root, joint_body, module_first_body, joint_qpos, joint_dof, frame,
    drop_velocity, rest_pose, out,
):  # fmt: skip
    """Each joint's 14-dim local part, into out [N, n_joints, 14], for the body b the joint moves:

    angle, velocity (0 when drop_velocity), then its pose, in one of four frames (`frame`):

    - FRAME_MODULE (the MeMo reference code's for locomotion, get_full_robot_state_modules):
      R_b (9, row-major: xmat as is, world frame) and p_f - p_b (3, world frame), f =
      module_first_body[j], the body of the first joint of joint j's module (so a module's
      first joint has position 0; the reference's sign).
    - FRAME_MODULE_RELATIVE (the reference's grasping envs, "AllRel"): R_f^T R_b (9, row-major:
      the body's rotation in the frame of its module's first body, so a module reads the same
      wherever and however it is mounted) and p_f - p_b (3, world frame) as above.
    - FRAME_ROOT: R_root^T R_b (9, row-major) and R_root^T (p_b - p_root) (3).
      module_first_body is not read.
    - FRAME_REST (the reference's grasping envs as they run: DiffHand's get_ori() returns each
      joint's initial transform, which no step changes): rest_pose[j] (12), the pose
      FRAME_MODULE_RELATIVE gives at the rest configuration, the same every step.
      rest_pose is read in this frame only.
    """
    n, joints = out.shape[0], out.shape[1]
    for i in range(n):
        for j in range(joints):
            b = joint_body[j]
            o = out[i, j]
            o[0] = qpos[i, joint_qpos[j]]
            o[1] = 0.0 if drop_velocity else qvel[i, joint_dof[j]]
            if frame == FRAME_REST:
                for k in range(12):
                    o[2 + k] = rest_pose[j, k]
                continue
            if frame == FRAME_MODULE:
                for k in range(9):
                    o[2 + k] = xmat[i, b, k]
            else:
                a = root if frame == FRAME_ROOT else module_first_body[j]
                for r in range(3):  # (R_a^T R_b)[r, c] = sum_k R_a[k, r] R_b[k, c]
                    for c in range(3):
                        s = 0.0
                        for k in range(3):
                            s += xmat[i, a, 3 * k + r] * xmat[i, b, 3 * k + c]
                        o[2 + 3 * r + c] = s
            if frame == FRAME_ROOT:
                for r in range(3):
                    s = 0.0
                    for k in range(3):
                        s += (xpos[i, b, k] - xpos[i, root, k]) * xmat[i, root, 3 * k + r]
                    o[11 + r] = s
            else:
                f = module_first_body[j]
                for k in range(3):
                    o[11 + k] = xpos[i, f, k] - xpos[i, b, k]


@njit(cache=True, nogil=True)
def finish_step(
    warning, bad_warnings, seen, steps, episode_steps, terms, terminated, penalty_row,
    reward, eval_reward, truncated, done,
):  # fmt: skip
    """The env-level bookkeeping after physics and the task's evaluate, per env i, in one pass:

    - unstable: MuJoCo checks qpos, qvel and qacc for NaN, inf and huge values every substep,
      and on a hit resets the sim to qpos0 and counts a warning, so the state looks fine and
      only the counter (warning[i, w, 1], against `seen`) tells. Such an env gets no reward for
      the step (its terms are zeroed) and is terminated. (A bad value elsewhere in the state
      reaches qacc within a substep.)
    - reward = sum of the terms; eval_reward = the same without terms[penalty_row] (the
      action penalty: the paper's curves leave it out); steps += 1; truncated at episode_steps
      unless terminated.

    Returns the number of done (terminated or truncated) envs.
    """
    finished = 0
    for i in range(reward.shape[0]):
        count = 0
        for w in bad_warnings:
            count += warning[i, w, 1]  # mjWarningStat: (lastinfo, number)
        if count != seen[i]:
            seen[i] = count
            terms[:, i] = 0.0
            terminated[i] = True
        total = 0.0
        for k in range(terms.shape[0]):
            total += terms[k, i]
        reward[i] = total
        eval_reward[i] = total - terms[penalty_row, i]
        steps[i] += 1
        truncated[i] = steps[i] >= episode_steps and not terminated[i]
        done[i] = terminated[i] or truncated[i]
        finished += done[i]
    return finished


def warning_counts(warning, bad_warnings, ids) -> np.ndarray:
    """The instability warnings counted so far by sims `ids` (the `seen` of unstable_rows)."""
    return warning[ids][:, bad_warnings, 1].sum(axis=1)
