"""Running mean/std observation normaliser (stored with every checkpoint).

Counts are per element so that part of the vector (e.g. the local observations a set of frozen
modules was trained on) can be kept fixed while the rest keeps adapting (`update_mask`).
"""

from __future__ import annotations

import numpy as np
import torch


class RunningNorm:
    """x -> clip((x - mean) / sqrt(var + eps), -clip, clip), statistics in float64 numpy."""

    def __init__(self, dim: int, clip: float = 10.0, eps: float = 1e-8):
        self.mean = np.zeros(dim)
        self.var = np.ones(dim)
        self.count = np.full(dim, 1e-4)
        self.update_mask = np.ones(dim, dtype=bool)
        self.clip, self.eps = clip, eps
        self._cache: tuple[torch.Tensor, torch.Tensor] | None = None

    def update(self, x: np.ndarray) -> None:
        """x [N, dim]: parallel (Chan et al.) merge of the batch moments into the running ones."""
        n = x.shape[0]
        b_mean, b_var = x.mean(0), x.var(0)
        delta = b_mean - self.mean
        tot = self.count + n
        new_mean = self.mean + delta * n / tot
        m2 = self.var * self.count + b_var * n + delta**2 * self.count * n / tot
        m = self.update_mask
        self.mean[m], self.var[m], self.count[m] = new_mean[m], (m2 / tot)[m], tot[m]
        self._cache = None

    def _tensors(self) -> tuple[torch.Tensor, torch.Tensor]:
        if self._cache is None:
            mean = torch.as_tensor(self.mean, dtype=torch.float32)
            inv = torch.as_tensor(1.0 / np.sqrt(self.var + self.eps), dtype=torch.float32)
            self._cache = (mean, inv)
        return self._cache

    def __call__(self, x: torch.Tensor, out: torch.Tensor | None = None) -> torch.Tensor:
        """x [..., dim] float32 tensor -> normalised tensor of the same shape (written into
        `out` when given: no allocation in the rollout loop)."""
        mean, inv = self._tensors()
        return torch.sub(x, mean, out=out).mul_(inv).clamp_(-self.clip, self.clip)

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

    def __call__(self, reward: np.ndarray, done: np.ndarray) -> np.ndarray:
        self.ret = self.ret * self.gamma + reward
        self._update_stats(self.ret)
        self.ret[done] = 0.0
        return reward / np.sqrt(self.stats.var[0] + self.eps)

    def _update_stats(self, x: np.ndarray) -> None:
        """RunningNorm.update for this one scalar in Python floats (called every env step, where
        the general vector version's numpy overhead was ~5% of the rollout)."""
        st = self.stats
        if not st.update_mask[0]:
            return
        n = x.shape[0]
        b_mean = float(x.sum()) / n
        dev = x - b_mean
        b_var = float(dev @ dev) / n
        mean, var, count = float(st.mean[0]), float(st.var[0]), float(st.count[0])
        delta, tot = b_mean - mean, count + n
        st.mean[0] = mean + delta * n / tot
        st.var[0] = (var * count + b_var * n + delta**2 * count * n / tot) / tot
        st.count[0] = tot
        st._cache = None

    def state_dict(self) -> dict:
        return {"ret": self.ret.copy(), "stats": self.stats.state_dict(), "gamma": self.gamma}

    def load_state_dict(self, d: dict) -> None:
        if len(d["ret"]) == len(self.ret):
            self.ret = np.array(d["ret"])
        self.stats = RunningNorm.from_state_dict(d["stats"])
