"""Running mean/std observation normaliser (stored with every checkpoint).

Counts are per element so that part of the vector (e.g. the local observations a set of frozen
modules was trained on) can be kept fixed while the rest keeps adapting (`update_mask`).
"""

from __future__ import annotations

import numpy as np
import torch
from numba import njit


class RunningNorm:
    """x -> clip((x - mean) / sqrt(var + eps), -clip, clip), statistics in float64 numpy."""

    def __init__(self, dim: int, clip: float = 10.0, eps: float = 1e-8):
        self.mean = np.zeros(dim)
        self.var = np.ones(dim)
        self.count = np.full(dim, 1e-4)
        self.update_mask = np.ones(dim, dtype=bool)
        self.clip, self.eps = clip, eps
        # The float32 statistics the observations are normalised with (mean, 1 / std), kept in
        # place so that a rollout's normaliser always reads the current ones; rebuilt from the
        # float64 ones when `_cache` is None (after a direct write to mean / var).
        self._mean32, self._inv32 = np.zeros(dim, np.float32), np.ones(dim, np.float32)
        self._cache: tuple[torch.Tensor, torch.Tensor] | None = None

    def update(self, x: np.ndarray) -> None:
        """x [N, dim]: parallel (Chan et al.) merge of the batch moments into the running ones,
        and the float32 statistics refreshed: one compiled pass, since with per-step statistics
        (the reference's) it runs after every env step (~12 numpy calls before: ~4% of a
        rollout's time)."""
        n = x.shape[0]
        _merge_batch(
            np.ascontiguousarray(x).reshape(n, -1), self.mean, self.var, self.count, self.update_mask,
            self.eps, self._mean32, self._inv32,
        )  # fmt: skip
        self._cache = (torch.from_numpy(self._mean32), torch.from_numpy(self._inv32))

    def _tensors(self) -> tuple[torch.Tensor, torch.Tensor]:
        """Views of the float32 statistics (rebuilt first after a direct write to the float64 ones)."""
        if self._cache is None:
            self._mean32[:] = self.mean
            self._inv32[:] = 1.0 / np.sqrt(self.var + self.eps)
            self._cache = (torch.from_numpy(self._mean32), torch.from_numpy(self._inv32))
        return self._cache

    def __call__(self, x: torch.Tensor, out: torch.Tensor | None = None) -> torch.Tensor:
        """x [..., dim] float32 tensor -> normalised tensor of the same shape (written into
        `out` when given: no allocation in the rollout loop)."""
        mean, inv = self._tensors()
        return torch.sub(x, mean, out=out).mul_(inv).clamp_(-self.clip, self.clip)

    def rollout_normalizer(self):
        """`fn(x, raw_out, out)`: copies float32 numpy rows x into raw_out and writes `self(x)`
        into out, with the statistics as they are when it is called (`update` writes them in
        place; after a direct write to mean / var, ask for a new one).

        The same float32 operations as __call__ (subtract, multiply, clip) in one compiled
        loop instead of a copy and three torch dispatches: the rollout does this once per env
        step on caches the physics has just evicted (~40 -> ~10 us per step, centipede-12)."""
        mean, inv = (t.numpy() for t in self._tensors())
        clip = np.float32(self.clip)

        def normalize(x: np.ndarray, raw_out: np.ndarray, out: np.ndarray) -> None:
            _copy_and_normalize(x, mean, inv, clip, raw_out, out)

        return normalize

    def state_dict(self) -> dict:
        return {
            "mean": self.mean.copy(),
            "var": self.var.copy(),
            "count": self.count.copy(),
            "update_mask": self.update_mask.copy(),
            "clip": self.clip,
        }

    @classmethod
    def from_state_dict(cls, d: dict) -> RunningNorm:
        norm = cls(len(d["mean"]), clip=d["clip"])
        norm.mean, norm.var = np.array(d["mean"], dtype=np.float64), np.array(d["var"], dtype=np.float64)
        norm.count = np.array(d["count"], dtype=np.float64)
        norm.update_mask = np.array(d["update_mask"], dtype=bool)
        return norm


class ReturnScaler:
    """Scales rewards by the running std of the discounted return (as Gymnasium's
    NormalizeReward): keeps value targets O(1) across robots without changing the optimum."""

    def __init__(self, num_envs: int, gamma: float, eps: float = 1e-8):
        self.ret = np.zeros(num_envs)
        self.stats = RunningNorm(1)
        self.gamma, self.eps = gamma, eps

    def scale(self, rewards: np.ndarray, dones: np.ndarray) -> np.ndarray:
        """A rollout's rewards [T, N] -> float32 scaled rewards [T, N], step by step as if
        called once per env step: step t's reward is divided by the std of the discounted
        returns seen up to and including step t. dones [T, N] end the discounted sums.

        Nothing here depends on the policy, so the rollout leaves it to after its last step:
        one compiled pass instead of ~15 numpy calls per step."""
        st = self.stats
        out = np.empty(rewards.shape, dtype=np.float32)
        _scale_rewards(
            rewards, dones, self.ret, st.mean, st.var, st.count, bool(st.update_mask[0]),
            self.gamma, self.eps, out,
        )  # fmt: skip
        st._cache = None
        return out

    def state_dict(self) -> dict:
        return {"ret": self.ret.copy(), "stats": self.stats.state_dict(), "gamma": self.gamma}

    def load_state_dict(self, d: dict) -> None:
        if len(d["ret"]) == len(self.ret):
            self.ret = np.array(d["ret"])
        self.stats = RunningNorm.from_state_dict(d["stats"])


# -- compiled loops ------------------------------------------------------------------------------
@njit(cache=True, nogil=True)
def _column_moments(x):
    """Per-column mean and (population) variance of x [N, D], two passes in float64: one
    compiled loop instead of numpy's temporaries (a 2048 x 660 rollout: ~4 -> ~1 ms)."""
    n, d = x.shape
    mean, var = np.zeros(d), np.zeros(d)
    for i in range(n):
        for j in range(d):
            mean[j] += x[i, j]
    mean /= n
    for i in range(n):
        for j in range(d):
            dev = x[i, j] - mean[j]
            var[j] += dev * dev
    return mean, var / n


@njit(cache=True, nogil=True)
def _merge_batch(x, mean, var, count, mask, eps, mean32, inv32):
    """RunningNorm.update's merge, in place: the numpy expressions it replaced, term for term and
    in their order (so the statistics are the same to the bit), for the columns in `mask`; then
    every column's float32 mean and 1 / sqrt(var + eps), as torch's float32 cast rounds them."""
    n = x.shape[0]
    b_mean, b_var = _column_moments(x)
    for j in range(mean.shape[0]):
        if mask[j]:
            delta = b_mean[j] - mean[j]
            tot = count[j] + n
            new_mean = mean[j] + delta * n / tot
            m2 = var[j] * count[j] + b_var[j] * n + delta * delta * count[j] * n / tot
            mean[j], var[j], count[j] = new_mean, m2 / tot, tot
        mean32[j] = np.float32(mean[j])
        inv32[j] = np.float32(1.0 / np.sqrt(var[j] + eps))


@njit(cache=True, nogil=True)
def _copy_and_normalize(x, mean, inv, clip, raw_out, out):
    """raw_out = x; out[i, j] = clip((x[i, j] - mean[j]) * inv[j], -clip, clip), all float32."""
    for i in range(x.shape[0]):
        for j in range(x.shape[1]):
            raw_out[i, j] = x[i, j]
            y = (x[i, j] - mean[j]) * inv[j]
            out[i, j] = min(max(y, -clip), clip)


@njit(cache=True, nogil=True)
def _scale_rewards(rewards, dones, ret, mean, var, count, update, gamma, eps, out):
    """ReturnScaler.scale's loop. ret [N] (the discounted sums) and the one-element mean, var,
    count arrays (the running moments of ret, Chan et al.'s parallel merge) are updated in place."""
    T, n = rewards.shape
    for t in range(T):
        for i in range(n):
            ret[i] = ret[i] * gamma + rewards[t, i]
        if update:
            b_mean = 0.0
            for i in range(n):
                b_mean += ret[i]
            b_mean /= n
            b_var = 0.0
            for i in range(n):
                b_var += (ret[i] - b_mean) ** 2
            b_var /= n
            delta, tot = b_mean - mean[0], count[0] + n
            m2 = var[0] * count[0] + b_var * n + delta**2 * count[0] * n / tot
            mean[0] = mean[0] + delta * n / tot
            var[0] = m2 / tot
            count[0] = tot
        scale = np.sqrt(var[0] + eps)
        for i in range(n):
            out[t, i] = rewards[t, i] / scale
            if dones[t, i]:
                ret[i] = 0.0
