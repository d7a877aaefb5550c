"""PPO on a batched env, readable top to bottom (CleanRL's ppo_continuous_action is the model).

One iteration = `collect` (num_steps x num_envs transitions, one torch thread, no autograd) then
`update` (epochs x minibatches of the clipped objective, `update_threads` torch threads).
Observations are normalised with running statistics that take in every step's observations as
they arrive (the reference's VecNormalize; obs_norm_update "rollout": frozen during a rollout and
refreshed after it); the update reads the normalised observations stored while acting, so it
sees exactly what the policy saw.

Where the time goes (docs/SPEED.md, "Training"): the env step dominates collection, so the loop
does per step only what the next action needs (normalise, actor forward, sample with noise drawn
for the whole rollout up front), in few calls; reward scaling, truncation bootstraps, episode
sums, values, log-probs and GAE are computed for the whole rollout after its last step (the same
functions of the same inputs). The update steps Adam on all parameters as one flat tensor.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import asdict, dataclass

import numpy as np
import torch
from numba import njit
from torch import nn

from memo.normalize import ReturnScaler, RunningNorm

LOG_SQRT_2PI = 0.5 * math.log(2 * math.pi)


OBS_NORM_UPDATES = ("rollout", "step")


@dataclass
class PPOConfig:
    """PPO settings; defaults are the paper's locomotion values."""

    total_steps: int = 1_000_000  # env steps over the whole run (all envs together)
    num_envs: int = 8  # parallel envs in the batched env
    num_steps: int = 2048  # steps per env per rollout
    lr: float = 3e-4  # Adam learning rate, decayed linearly when anneal_lr
    anneal_lr: bool = True
    # The decay reaches 0 at this many env steps (the reference code decays over its 8M-step
    # horizon, so a shorter run keeps nearly the whole lr); None: at the end of this run.
    lr_horizon_steps: int | None = 8_000_000
    epochs: int = 10  # passes over each rollout
    minibatches: int = 32  # minibatches per epoch (8 x 2048 / 32 = 512 samples each)
    gamma: float = 0.995
    gae_lambda: float = 0.95
    clip: float = 0.2  # PPO ratio clip
    # Early stop of an update (Stable-Baselines3's target_kl): the update ends, before that
    # minibatch's Adam step, at the first minibatch whose approx. KL from the rollout's policy
    # exceeds 1.5 x target_kl. None (the reference's, and the default): every epoch runs.
    target_kl: float | None = None
    ent_coef: float = 0.0
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    norm_adv: bool = True  # normalise advantages to mean 0, std 1
    adv_norm: str = "batch"  # over the whole rollout once (reference) | "minibatch" each
    clip_value_loss: bool = True  # the value loss clipped around the rollout's values (reference)
    normalize_obs: bool = True  # running mean/std of observations, stored with the checkpoint
    # When the statistics take in new observations: "step", each step's as it arrives, the next
    # observation normalised with them (the reference code's VecNormalize); "rollout", all of a
    # rollout's after it (this project's choice before 2026-12-15). It matters where the
    # statistics start fresh under a trained network: per rollout, a transfer's first rollout is
    # normalised by the reset observations alone (docs/MEMO.md, item 10).
    obs_norm_update: str = "step"
    scale_reward: bool = True  # divide rewards by the running std of the discounted return
    collect_threads: int = 1  # torch threads while stepping: more spin against MuJoCo's threads
    # Torch intra-op threads for the update. 1 on purpose (docs/SPEED.md): on a quiet machine 2
    # took 10-35% off the update, but whenever anything else runs on the cores its OpenMP
    # threads spin-wait for each other: updates 5-50x slower. critic_thread uses the second
    # core without that failure.
    update_threads: int = 1
    # The critic's forward/backward on a second thread during the update (PPO._backward).
    # None: when the env steps physics on more than one thread, i.e. the run owns the cores.
    critic_thread: bool | None = None

    def __post_init__(self):
        for name in ("total_steps", "num_envs", "num_steps", "epochs", "minibatches"):
            if not isinstance(getattr(self, name), int) or getattr(self, name) < 1:
                raise ValueError(f"{name} must be a positive integer, got {getattr(self, name)!r}")
        if self.batch_size % self.minibatches:
            raise ValueError(
                f"minibatches ({self.minibatches}) must divide the rollout of num_envs x num_steps = "
                f"{self.batch_size} samples"
            )
        if self.total_steps < self.batch_size:
            raise ValueError(
                f"total_steps ({self.total_steps}) is less than one rollout (num_envs x num_steps = {self.batch_size})"
            )
        if not (self.lr > 0 and math.isfinite(self.lr)):
            raise ValueError(f"lr must be a positive number, got {self.lr}")
        if not 0 < self.gamma <= 1 or not 0 <= self.gae_lambda <= 1 or not self.clip > 0:
            raise ValueError("gamma must be in (0, 1], gae_lambda in [0, 1] and clip > 0")
        if self.target_kl is not None and not (self.target_kl > 0 and math.isfinite(self.target_kl)):
            raise ValueError(f"target_kl must be a positive number or None, got {self.target_kl}")
        if self.lr_horizon_steps is not None and self.lr_horizon_steps < 1:
            raise ValueError(f"lr_horizon_steps must be positive or None, got {self.lr_horizon_steps}")
        if self.adv_norm not in ("batch", "minibatch"):
            raise ValueError(f"adv_norm must be 'batch' or 'minibatch', got {self.adv_norm!r}")
        if self.obs_norm_update not in OBS_NORM_UPDATES:
            raise ValueError(
                f"obs_norm_update must be one of {OBS_NORM_UPDATES}, got {self.obs_norm_update!r}"
            )

    @property
    def batch_size(self) -> int:
        return self.num_envs * self.num_steps

    @property
    def lr_horizon_updates(self) -> int:
        """Updates over which the lr decays to 0 (the run's own, or lr_horizon_steps')."""
        if self.lr_horizon_steps is None:
            return self.num_updates
        return max(1, self.lr_horizon_steps // self.batch_size)

    @classmethod
    def from_dict(cls, d: dict) -> PPOConfig:
        # a run configured before obs_norm_update existed updated its statistics per rollout
        return cls(**{"obs_norm_update": "rollout", **d})

    @property
    def num_updates(self) -> int:
        return max(1, self.total_steps // self.batch_size)

    def to_dict(self) -> dict:
        return asdict(self)


# This project's earlier PPO: the "old" settings of the faithful-MeMo comparison (docs/RESULTS.md).
LEGACY_PPO = {
    "lr_horizon_steps": None,
    "adv_norm": "minibatch",
    "clip_value_loss": False,
    "obs_norm_update": "rollout",
}


@contextmanager
def flush_denormals() -> Iterator[None]:
    """Denormal floats (|x| < 1.2e-38) read and written as zero while training.

    Saturated tanh units pass back gradients of 1e-30 and below, and x86 handles denormal
    operands in microcode: with a saturated first layer, its weight-gradient GEMM
    (64 x 512 x 660) took 2.0 ms instead of 0.33 ms. (A fresh centipede-12 policy has no
    denormals, and there it changes nothing, measured.) Values that small change no update.
    PyTorch has no getter for the flag, so its default (off) is what is restored.
    """
    torch.set_flush_denormal(True)
    try:
        yield
    finally:
        torch.set_flush_denormal(False)


# -- pure functions ------------------------------------------------------------------------------
def compute_gae(
    rewards: torch.Tensor,
    values: torch.Tensor,
    dones: torch.Tensor,
    last_value: torch.Tensor,
    gamma: float,
    lam: float,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Generalised advantage estimation.

    rewards, values, dones: [T, B]; dones[t] = 1 when the episode ended with transition t
    (terminated or truncated; a truncation's bootstrap value is already folded into rewards[t]).
    last_value: [B], the value of the observation after the last transition.
    Returns (advantages [T, B], returns = advantages + values [T, B]).
    """
    adv = torch.empty_like(rewards)
    _gae(rewards.numpy(), values.numpy(), dones.numpy(), last_value.numpy(), gamma, lam, adv.numpy())
    return adv, adv + values


@njit(cache=True)
def _gae(rewards, values, dones, last_value, gamma, lam, adv):
    """compute_gae's backward recursion on float32 arrays, into adv (a compiled loop: as 256
    steps of torch ops it took ~7 ms per rollout)."""
    T, B = rewards.shape
    gamma, lam = np.float32(gamma), np.float32(lam)
    one = np.float32(1.0)
    for b in range(B):
        running = np.float32(0.0)
        for t in range(T - 1, -1, -1):
            next_value = last_value[b] if t == T - 1 else values[t + 1, b]
            alive = one - dones[t, b]
            delta = rewards[t, b] + gamma * next_value * alive - values[t, b]
            running = delta + gamma * lam * alive * running
            adv[t, b] = running


def gaussian_log_prob(actions: torch.Tensor, mean: torch.Tensor, log_std: torch.Tensor) -> torch.Tensor:
    """Diagonal Gaussian log-density. actions, mean [..., A], log_std [A] -> [...]."""
    return _GaussianLogProb.apply(actions, mean, log_std)


class _GaussianLogProb(torch.autograd.Function):
    """log N(a; mean, exp(log_std)^2) summed over the last dim, with its gradient written out.

    As nine autograd ops (sub, exp, mul, pow, ...) it cost ~200 us more per 512-row minibatch
    than this one node, about an eighth of the actor's whole update step (measured; the
    gradients agree with autograd's, tests/memo/test_ppo.py)."""

    @staticmethod
    def forward(ctx, actions, mean, log_std):
        inv_std = torch.exp(-log_std)
        z = (actions - mean) * inv_std
        ctx.save_for_backward(z, inv_std)
        return z.square().sum(-1).mul_(-0.5) - (log_std.sum() + LOG_SQRT_2PI * mean.shape[-1])

    @staticmethod
    def backward(ctx, grad):
        # d logp / d mean = z / std = -d logp / d actions; d logp / d log_std = z^2 - 1
        z, inv_std = ctx.saved_tensors
        gz = z * grad.unsqueeze(-1)
        d_mean = gz * inv_std
        d_actions = -d_mean if ctx.needs_input_grad[0] else None
        d_log_std = None
        if ctx.needs_input_grad[2]:
            d_log_std = (gz * z).reshape(-1, z.shape[-1]).sum(0) - grad.sum()
        return d_actions, d_mean if ctx.needs_input_grad[1] else None, d_log_std


STAT_NAMES = ("pg_loss", "v_loss", "approx_kl", "clipfrac")
MINIBATCH_KEYS = ("obs", "actions", "logp", "adv", "returns")  # what the losses read (+ values when clipped)


def policy_loss(
    policy: nn.Module, mb: dict[str, torch.Tensor], cfg: PPOConfig, gen: torch.Generator | None = None
) -> tuple[torch.Tensor, torch.Tensor]:
    """Clipped surrogate - entropy bonus on one minibatch of [M, ...] tensors: the actor's part.

    mb["adv"] comes normalised (over the rollout or the minibatch, cfg.adv_norm) when cfg.norm_adv.
    A modular policy trained with noise on its master output (policy.master_noise > 0, the
    "noise during RL" ablation) gets a fresh draw from `gen` in this forward, as dropout would:
    the log-prob of a stored action is then taken under another draw than the one it was
    sampled under (see PPO.collect). Returns (loss, detached [pg_loss, approx_kl, clipfrac])."""
    noise = getattr(policy, "master_noise", 0.0)
    mean = policy.action_mean(mb["obs"], noise, gen) if noise > 0 else policy.action_mean(mb["obs"])
    logp = gaussian_log_prob(mb["actions"], mean, policy.log_std)
    log_ratio = logp - mb["logp"]
    ratio = log_ratio.exp()
    adv = mb["adv"]
    pg_loss = torch.max(-adv * ratio, -adv * ratio.clamp(1 - cfg.clip, 1 + cfg.clip)).mean()
    loss = pg_loss
    if cfg.ent_coef:  # the default 0 skips the term: its four ops and their backward
        loss = loss - cfg.ent_coef * (policy.log_std + 0.5 + LOG_SQRT_2PI).sum()
    with torch.no_grad():  # a tensor, not floats: .item() per minibatch costs more than the math
        stats = torch.stack(
            [pg_loss, ((ratio - 1) - log_ratio).mean(), ((ratio - 1).abs() > cfg.clip).float().mean()]
        )
    return loss, stats


def normalize_batch_advantages(adv: torch.Tensor) -> torch.Tensor:
    """The whole rollout's advantages to mean 0, std 1, once per update (the reference code's
    normalisation, its 1e-5 included)."""
    return (adv - adv.mean()) / (adv.std() + 1e-5)


def normalize_advantages(adv: torch.Tensor, minibatches: int) -> None:
    """In place: each of the `minibatches` consecutive slices of adv to mean 0, std 1 (PPO's
    per-minibatch advantage normalisation, for all minibatches of an epoch in one call)."""
    rows = adv[: adv.shape[0] // minibatches * minibatches].view(minibatches, -1)
    rows.sub_(rows.mean(1, keepdim=True)).div_(rows.std(1, keepdim=True) + 1e-8)


def value_loss(policy: nn.Module, mb: dict[str, torch.Tensor], cfg: PPOConfig) -> torch.Tensor:
    """The critic's squared error / 2 (the critic shares no parameter with the actor); with
    cfg.clip_value_loss the larger of it and the error of the value clipped to within cfg.clip
    of the rollout's value (the reference code's, from OpenAI baselines)."""
    values = policy.value(mb["obs"])
    error = (values - mb["returns"]).pow(2)
    if cfg.clip_value_loss:
        old = mb["values"]
        clipped = old + (values - old).clamp(-cfg.clip, cfg.clip)
        error = torch.max(error, (clipped - mb["returns"]).pow(2))
    return 0.5 * error.mean()


def ppo_loss(
    policy: nn.Module, mb: dict[str, torch.Tensor], cfg: PPOConfig, gen: torch.Generator | None = None
) -> tuple[torch.Tensor, torch.Tensor]:
    """Clipped surrogate + value loss - entropy bonus. Returns (loss, detached STAT_NAMES [4])."""
    pi_loss, pi_stats = policy_loss(policy, mb, cfg, gen)
    v_loss = value_loss(policy, mb, cfg)
    return pi_loss + cfg.vf_coef * v_loss, _stats(pi_stats, v_loss)


def _stats(pi_stats: torch.Tensor, v_loss: torch.Tensor) -> torch.Tensor:
    """[pg_loss, approx_kl, clipfrac] and v_loss -> the STAT_NAMES order."""
    with torch.no_grad():
        return torch.cat([pi_stats[:1], v_loss.detach().reshape(1), pi_stats[1:]])


def _value_backward(policy: nn.Module, mb: dict[str, torch.Tensor], cfg: PPOConfig) -> torch.Tensor:
    """The critic's part of the update, run on the critic thread (its own denormal flag)."""
    with flush_denormals():
        v_loss = value_loss(policy, mb, cfg)
        (cfg.vf_coef * v_loss).backward()
    return v_loss.detach()


def final_observations(info: dict, done: np.ndarray) -> np.ndarray:
    """The true last observation of every finished env, [n_done, obs_dim].

    Accepts `info["final_obs"]` either as [N, obs_dim] (rows of finished envs valid) or as
    [n_done, obs_dim] (finished envs only, in env order).
    """
    final = np.asarray(info["final_obs"])
    return final[done] if final.shape[0] == done.shape[0] else final


def _truncation(t: int, term, trunc, done: np.ndarray, info: dict) -> tuple[int, np.ndarray, np.ndarray]:
    """(t, envs truncated but not terminated at step t, their final observations)."""
    final = final_observations(info, done)
    keep = np.asarray(trunc)[done] & ~np.asarray(term)[done]
    return t, np.flatnonzero(done)[keep], final[keep]


@njit(cache=True, nogil=True)
def _sample_actions(mean, std, noise, action, clipped):
    """action = mean + std * noise, the Gaussian sample the log-prob is of; clipped = the same
    clipped to [-1, 1], what the env is sent. mean, noise, action, clipped [N, A], std [A]."""
    for i in range(mean.shape[0]):
        for k in range(mean.shape[1]):
            a = mean[i, k] + std[k] * noise[i, k]
            action[i, k] = a
            clipped[i, k] = min(max(a, np.float32(-1.0)), np.float32(1.0))


@njit(cache=True, nogil=True)
def _record_step(reward, eval_reward, term, trunc, rewards_out, eval_out, dones_out) -> bool:
    """Step t's rewards and dones into the rollout's rows; True if any env was truncated."""
    any_trunc = False
    for i in range(reward.shape[0]):
        rewards_out[i], eval_out[i] = reward[i], eval_reward[i]
        dones_out[i] = term[i] or trunc[i]
        any_trunc |= trunc[i]
    return any_trunc


@njit(cache=True)
def _episode_ends(rewards, evals, dones, ep_return, ep_eval, ep_len):
    """Walks a rollout's [T, N] rewards and dones from the running per-env sums (updated in
    place); returns the finished episodes' (return, eval return, length) rows, in order."""
    T, n = rewards.shape
    ends = np.empty((dones.sum(), 3))
    k = 0
    for t in range(T):
        for i in range(n):
            ep_return[i] += rewards[t, i]
            ep_eval[i] += evals[t, i]
            ep_len[i] += 1
            if dones[t, i]:
                ends[k, 0], ends[k, 1], ends[k, 2] = ep_return[i], ep_eval[i], ep_len[i]
                ep_return[i], ep_eval[i], ep_len[i] = 0.0, 0.0, 0
                k += 1
    return ends


class FlatParameters:
    """Trainable parameters made views of one flat tensor, and their gradients of another.

    Zeroing, clipping and Adam then run one kernel over every parameter rather than one per
    tensor: 25 -> ~5 ms of each centipede-12 update (40 minibatches of a 13-tensor MLP policy,
    measured). Backward accumulates into the preset gradient views in place, so they stay
    views; nothing may set a parameter's .grad to None or replace its .data afterwards.
    """

    def __init__(self, params: list[nn.Parameter]):
        n = sum(p.numel() for p in params)
        self.data, self.grad = torch.zeros(n), torch.zeros(n)
        self.data.grad = self.grad  # what Adam reads
        self.sizes = [p.numel() for p in params]
        offset = 0
        for p, k in zip(params, self.sizes, strict=True):
            self.data[offset : offset + k].copy_(p.detach().reshape(-1))
            p.data = self.data[offset : offset + k].view_as(p)
            p.grad = self.grad[offset : offset + k].view_as(p)
            offset += k

    def check(self, params: list[nn.Parameter]) -> None:
        """Raise if something replaced a parameter's .data or .grad (a `zero_grad()` with its
        default set_to_none, a `.to()`): Adam would then silently stop updating it."""
        offset = 0
        for i, (p, k) in enumerate(zip(params, self.sizes, strict=True)):
            at = offset * self.data.element_size()
            if (
                p.data_ptr() != self.data.data_ptr() + at
                or p.grad is None
                or (p.grad.data_ptr() != self.grad.data_ptr() + at)
            ):
                raise RuntimeError(
                    f"parameter {i} {tuple(p.shape)} is no longer a view of PPO's flat parameters "
                    "(was .grad set to None, e.g. by zero_grad(), or .data replaced?); "
                    "zero the gradients with trainer.flat.grad.zero_() instead"
                )
            offset += k

    def clip_grad_norm(self, max_norm: float) -> torch.Tensor:
        """torch.nn.utils.clip_grad_norm_ on the flat gradient (same coefficient, 2 ops)."""
        norm = torch.linalg.vector_norm(self.grad)
        self.grad.mul_(torch.clamp(max_norm / (norm + 1e-6), max=1.0))
        return norm


# -- the trainer ---------------------------------------------------------------------------------
class PPO:
    """Holds everything a run must checkpoint: policy, optimiser, normaliser, RNG, counters."""

    def __init__(
        self, env, policy: nn.Module, cfg: PPOConfig, seed: int = 0, norm: RunningNorm | None = None
    ):
        self.env, self.policy, self.cfg = env, policy, cfg
        self.params = [p for p in policy.parameters() if p.requires_grad]
        self.flat = FlatParameters(self.params)
        use_thread = cfg.critic_thread if cfg.critic_thread is not None else getattr(env, "nthread", 1) > 1
        self._critic_thread = ThreadPoolExecutor(1, thread_name_prefix="critic") if use_thread else None
        # fused: one kernel for all parameters (the per-tensor loop cost ~1 ms per step)
        self.opt = torch.optim.Adam([self.flat.data], lr=cfg.lr, eps=1e-5, fused=True)
        self.norm = norm if norm is not None else RunningNorm(env.obs_dim)
        self.scaler = ReturnScaler(env.num_envs, cfg.gamma) if cfg.scale_reward else None
        self.gen = torch.Generator().manual_seed(seed)
        self.seed = seed
        self.global_step, self.update_idx = 0, 0
        self.obs: np.ndarray | None = None
        n = env.num_envs
        self.ep_return, self.ep_eval, self.ep_len = np.zeros(n), np.zeros(n), np.zeros(n, dtype=np.int64)
        self._has_success = getattr(getattr(env, "config", None), "kind", None) == "grasp"

    # -- state ----------------------------------------------------------------------------------
    def state_dict(self) -> dict:
        return {
            "policy": self.policy.state_dict(),
            "optimizer": self.opt.state_dict(),
            "normalizer": self.norm.state_dict(),
            "scaler": self.scaler.state_dict() if self.scaler else None,
            "torch_rng": self.gen.get_state(),
            "global_step": self.global_step,
            "update_idx": self.update_idx,
            "ppo_config": self.cfg.to_dict(),
            # The in-flight episodes, so a resumed run continues them (exactly, when the env
            # can hand out its simulator state; otherwise its envs restart).
            "env_state": self.env.get_state()
            if hasattr(self.env, "get_state") and self.obs is not None
            else None,
            "obs": None if self.obs is None else self.obs.copy(),
            "episode_acc": (self.ep_return.copy(), self.ep_eval.copy(), self.ep_len.copy()),
        }

    def load_state_dict(self, d: dict) -> None:
        self.policy.load_state_dict(d["policy"])
        self.opt.load_state_dict(d["optimizer"])
        self.norm = RunningNorm.from_state_dict(d["normalizer"])
        if self.scaler and d.get("scaler"):
            self.scaler.load_state_dict(d["scaler"])
        self.gen.set_state(d["torch_rng"])
        self.global_step, self.update_idx = d["global_step"], d["update_idx"]
        if d.get("env_state") is not None and hasattr(self.env, "set_state"):
            self.env.set_state(d["env_state"])
            self.obs = d["obs"].copy()
            self.ep_return, self.ep_eval, self.ep_len = (a.copy() for a in d["episode_acc"])
        else:
            self.obs = None

    def _reset(self) -> None:
        # Each update index gets its own env seed, so a resumed run restarts its envs exactly
        # as an uninterrupted one would have if it had also reset at that update.
        self.obs = self.env.reset(seed=self.seed * 100_003 + self.update_idx)
        if self.cfg.normalize_obs and self.update_idx == 0:
            self.norm.update(self.obs)
        self.ep_return[:], self.ep_eval[:], self.ep_len[:] = 0, 0, 0

    # -- one iteration --------------------------------------------------------------------------
    def iterate(self) -> dict:
        """Collect one rollout and update on it. Returns the metrics row for this update."""
        if self.obs is None:
            self._reset()
        t0 = time.perf_counter()
        rollout, episodes = self.collect()
        t1 = time.perf_counter()
        losses = self.update(rollout)
        t2 = time.perf_counter()
        self.update_idx += 1
        steps = self.cfg.batch_size
        return {
            "update": self.update_idx,
            "steps": self.global_step,
            "return": float(np.mean(episodes["return"])) if episodes["return"] else float("nan"),
            "eval_return": float(np.mean(episodes["eval"])) if episodes["eval"] else float("nan"),
            "episodes": len(episodes["return"]),
            **(
                {"success_rate": float(np.mean(episodes["success"])) if episodes["success"] else float("nan")}
                if self._has_success
                else {}
            ),
            "steps_per_s": steps / (t2 - t0),
            "collect_s": t1 - t0,
            "update_s": t2 - t1,
            "lr": self.opt.param_groups[0]["lr"],
            **losses,
        }

    def collect(self) -> tuple[dict[str, torch.Tensor], dict[str, list]]:
        """num_steps x num_envs transitions -> rollout tensors [T, N, ...] and finished episodes.

        The returned tensors are buffers reused by the next collect (update consumes them first).
        """
        cfg, env, policy = self.cfg, self.env, self.policy
        T, N = cfg.num_steps, env.num_envs
        buf, raw = self._rollout_buffers(T, N, env.obs_dim, env.act_dim)
        obs_np, means_np, actions_np = (buf[k].numpy() for k in ("obs", "means", "actions"))
        truncations: list[tuple[int, np.ndarray, np.ndarray]] = []
        torch.set_num_threads(cfg.collect_threads)
        # All the rollout's sampling noise in one draw: [T, N, A].
        noise = torch.randn((T, N, env.act_dim), generator=self.gen).numpy()
        with torch.inference_mode():
            # The loop runs on caches the physics has just evicted, so each step makes few
            # calls: compiled loops for the numpy work, one preallocated actor for the torch.
            normalize, actor = self._rollout_normalizer(), self._rollout_actor(N)
            log_std = policy.log_std
            std = log_std.exp().numpy()
            per_step = cfg.normalize_obs and cfg.obs_norm_update == "step"
            for t in range(T):
                normalize(self.obs, raw["obs"][t], obs_np[t])
                actor(buf["obs"][t], out=buf["means"][t])
                _sample_actions(means_np[t], std, noise[t], actions_np[t], raw["clipped"])
                self.obs, reward, term, trunc, info = env.step(raw["clipped"])
                if per_step:  # the next step's observation is normalised with itself taken in
                    self.norm.update(self.obs)  # in place: `normalize` reads the new statistics
                # What the rewards need (scaling, episode sums, truncation bootstraps) waits
                # for the end of the rollout: none of it changes the next action.
                eval_reward = info.get("eval_return_term", reward)
                if _record_step(
                    reward, eval_reward, term, trunc, raw["rewards"][t], raw["eval"][t], raw["dones"][t]
                ):
                    truncations.append(_truncation(t, term, trunc, raw["dones"][t], info))
                if "success" in info:
                    raw["success"][t] = info["success"]
            # Whole-rollout batched calls: nothing in the loop above depends on them.
            flat_obs = buf["obs"].view(T * N, -1)
            buf["values"].copy_(policy.value(flat_obs).view(T, N))
            buf["logp"].copy_(gaussian_log_prob(buf["actions"], buf["means"], log_std))
            last_value = policy.value(self._normalize(torch.from_numpy(self.obs)))
            buf["rewards"].copy_(torch.from_numpy(self._bootstrapped_rewards(raw, truncations)))
        buf["dones"].copy_(torch.from_numpy(raw["dones"]))
        episodes = self._finished_episodes(raw)
        self.global_step += T * N
        if cfg.normalize_obs and cfg.obs_norm_update == "rollout":
            self.norm.update(raw["obs"].reshape(T * N, -1))
        adv, returns = compute_gae(
            buf["rewards"], buf["values"], buf["dones"], last_value, cfg.gamma, cfg.gae_lambda
        )
        buf["adv"], buf["returns"] = adv, returns
        return {k: v for k, v in buf.items() if k != "means"}, episodes

    def _rollout_actor(self, N: int):
        """The policy's rollout actor; for a modular policy trained with noise on its master
        output (policy.master_noise > 0: the ablation "noise injected during RL instead of IL",
        the RL-trained counterpart of imitation's noise_std), a fresh draw from self.gen at
        every step, so the actions are sampled, and their log-probs taken, under it.

        The update (policy_loss) draws afresh again, as a dropout-trained policy would: the
        ratio compares the stored log-prob (the rollout's draw) with one under a new draw, so
        it is not 1 on the first minibatch. That is the plain reading of "noise injected
        during RL", and what the reference code does (`train_rl.py` sets the noise before each
        rollout when `--use-noise` without SNI; `algo/ppo.py` sets it again around each
        minibatch's `evaluate_actions`; `GaussianNoise` draws anew in every forward)."""
        noise = getattr(self.policy, "master_noise", 0.0)
        return self.policy.rollout_actor(N, noise, self.gen) if noise > 0 else self.policy.rollout_actor(N)

    def _rollout_buffers(self, T: int, N: int, obs_dim: int, act_dim: int) -> tuple[dict, dict]:
        """Rollout tensors [T, N, ...] and numpy arrays of the env's raw outputs, allocated once.

        Allocated outside inference mode: the update saves them for backward."""
        key = (T, N, obs_dim, act_dim)
        if getattr(self, "_buffers_key", None) != key:
            self._buffers = {
                "obs": torch.zeros(T, N, obs_dim),
                "actions": torch.zeros(T, N, act_dim),
                "means": torch.zeros(T, N, act_dim),
                "logp": torch.zeros(T, N),
                "rewards": torch.zeros(T, N),
                "dones": torch.zeros(T, N),
                "values": torch.zeros(T, N),
            }
            self._raw = {
                "obs": np.zeros((T, N, obs_dim), dtype=np.float32),
                "rewards": np.zeros((T, N)),
                "eval": np.zeros((T, N)),
                "dones": np.zeros((T, N), dtype=bool),
                "success": np.zeros((T, N), dtype=bool),  # tasks with a success flag (grasp)
                "clipped": np.zeros((N, act_dim), dtype=np.float32),
            }
            self._buffers_key = key
        return self._buffers, self._raw

    def _normalize(self, obs, out: torch.Tensor | None = None) -> torch.Tensor:
        """obs [B, obs_dim] (numpy or float32 tensor) -> normalised float32 tensor (into `out`)."""
        x = torch.as_tensor(obs, dtype=torch.float32)
        if self.cfg.normalize_obs:
            return self.norm(x, out=out)
        return x if out is None else out.copy_(x)

    def _rollout_normalizer(self):
        """`fn(obs, raw_out, out)`: the env's float32 obs copied into raw_out, normalised into out."""
        if self.cfg.normalize_obs:
            return self.norm.rollout_normalizer()

        def copy(obs: np.ndarray, raw_out: np.ndarray, out: np.ndarray) -> None:
            raw_out[:], out[:] = obs, obs

        return copy

    def _bootstrapped_rewards(self, raw: dict, truncations: list) -> np.ndarray:
        """Scaled rewards [T, N]; a truncated (not terminated) episode adds gamma * V(final obs)."""
        if self.scaler:
            rewards = self.scaler.scale(raw["rewards"], raw["dones"])
        else:
            rewards = raw["rewards"].astype(np.float32)
        if truncations:
            final = np.concatenate([obs for _, _, obs in truncations])
            v_final = self.policy.value(self._normalize(final)).numpy()
            k = 0
            for t, idx, _ in truncations:
                rewards[t, idx] += np.float32(self.cfg.gamma) * v_final[k : k + len(idx)]
                k += len(idx)
        return rewards

    def _finished_episodes(self, raw: dict) -> dict[str, list]:
        """The rollout's finished episodes in the order they ended; unfinished sums carry on."""
        ends = _episode_ends(
            raw["rewards"], raw["eval"], raw["dones"], self.ep_return, self.ep_eval, self.ep_len
        )
        return {
            "return": ends[:, 0].tolist(),
            "eval": ends[:, 1].tolist(),
            "length": ends[:, 2].astype(int).tolist(),
            # the task's success flag at each finished episode's last step (grasp: lifted)
            "success": raw["success"][raw["dones"]].tolist() if self._has_success else [],
        }

    def update(self, rollout: dict[str, torch.Tensor]) -> dict:
        """epochs x minibatches of Adam on the flattened rollout [T*N, ...]."""
        cfg = self.cfg
        if cfg.anneal_lr:
            frac = 1.0 - self.update_idx / cfg.lr_horizon_updates
            self.opt.param_groups[0]["lr"] = cfg.lr * max(frac, 0.0)
        flat = {k: v.reshape(cfg.batch_size, *v.shape[2:]) for k, v in rollout.items()}
        if cfg.norm_adv and cfg.adv_norm == "batch":
            flat["adv"] = normalize_batch_advantages(flat["adv"])
        keys = MINIBATCH_KEYS + (("values",) if cfg.clip_value_loss else ())
        mb_size = cfg.batch_size // cfg.minibatches
        self.flat.check(self.params)
        torch.set_num_threads(cfg.update_threads)
        stats: list[torch.Tensor] = []
        with flush_denormals():
            self._epochs({k: flat[k] for k in keys}, mb_size, stats)
        torch.set_num_threads(cfg.collect_threads)
        out = dict(zip(STAT_NAMES, torch.stack(stats).mean(0).tolist(), strict=True))
        if cfg.target_kl is not None:  # how far the update went before the KL stopped it
            out["adam_steps"] = self._adam_steps
        var_y = flat["returns"].var()
        out["explained_var"] = (
            float(1 - (flat["returns"] - flat["values"]).var() / var_y) if var_y > 0 else float("nan")
        )
        return out

    def _epochs(self, flat: dict[str, torch.Tensor], mb_size: int, stats: list[torch.Tensor]) -> None:
        """The update's Adam steps; each minibatch's STAT_NAMES tensor is appended to stats."""
        cfg = self.cfg
        shuffled = self._shuffle_buffers(flat)
        self._adam_steps = 0
        for _ in range(cfg.epochs):
            # Shuffle once per epoch (one gather per tensor, into buffers allocated once: a fresh
            # 5 MB tensor per epoch cost its page faults again, ~10% of the update); minibatches
            # are then contiguous slices, the same as indexing with perm[start:end] each time.
            perm = torch.randperm(cfg.batch_size, generator=self.gen)
            for k, v in flat.items():
                torch.index_select(v, 0, perm, out=shuffled[k])
            if cfg.norm_adv and cfg.adv_norm == "minibatch":
                normalize_advantages(shuffled["adv"], cfg.minibatches)
            for start in range(0, mb_size * cfg.minibatches, mb_size):
                mb = {k: v[start : start + mb_size] for k, v in shuffled.items()}
                self.flat.grad.zero_()
                stats.append(self._backward(mb))
                if self._past_target_kl(stats[-1]):
                    return
                self.flat.clip_grad_norm(cfg.max_grad_norm)
                self.opt.step()
                self._adam_steps += 1

    def _past_target_kl(self, mb_stats: torch.Tensor) -> bool:
        """Whether this minibatch's approx. KL (measured before its step) ends the update."""
        limit = self.cfg.target_kl
        return limit is not None and float(mb_stats[STAT_NAMES.index("approx_kl")]) > 1.5 * limit

    def _backward(self, mb: dict[str, torch.Tensor]) -> torch.Tensor:
        """Gradients of the PPO loss on one minibatch; returns its STAT_NAMES values.

        With a critic thread, the critic's forward and backward run on it while the actor's run
        here: the two networks share no parameter, so the gradients are the ones the summed
        loss gives, bit for bit, and the MLP's two [512, obs] x [obs, 64] first layers run on
        both cores. (Threads, not torch's OpenMP pool: those spin-wait for each other and
        collapse when anything else runs on the cores, docs/MEMO.md.)"""
        cfg = self.cfg
        if self._critic_thread is None:
            loss, mb_stats = ppo_loss(self.policy, mb, cfg, self.gen)
            loss.backward()
            return mb_stats
        critic = self._critic_thread.submit(_value_backward, self.policy, mb, cfg)
        pi_loss, pi_stats = policy_loss(self.policy, mb, cfg, self.gen)
        pi_loss.backward()
        return _stats(pi_stats, critic.result())

    def _shuffle_buffers(self, flat: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        key = tuple((k, v.shape) for k, v in flat.items())
        if getattr(self, "_shuffle_key", None) != key:
            self._shuffled = {k: torch.empty_like(v) for k, v in flat.items()}
            self._shuffle_key = key
        return self._shuffled


def evaluate(env, policy: nn.Module, norm: RunningNorm | None, episodes: int, seed: int = 0) -> dict:
    """Deterministic (mean-action) returns over `episodes` finished episodes of a batched env."""
    obs = env.reset(seed=seed)
    n = env.num_envs
    ret, ev = np.zeros(n), np.zeros(n)
    out_ret, out_ev, out_success = [], [], []
    torch.set_num_threads(1)
    with torch.inference_mode():
        while len(out_ret) < episodes:
            x = torch.as_tensor(obs, dtype=torch.float32)
            x = norm(x) if norm is not None else x
            action = policy.action_mean(x).clamp(-1.0, 1.0).numpy()
            obs, reward, term, trunc, info = env.step(action)
            ret += reward
            ev += info.get("eval_return_term", reward)
            done = np.logical_or(term, trunc)
            for i in np.flatnonzero(done):
                out_ret.append(float(ret[i]))
                out_ev.append(float(ev[i]))
                if "success" in info:
                    out_success.append(bool(info["success"][i]))
            ret[done], ev[done] = 0, 0
    return {
        "return": float(np.mean(out_ret[:episodes])),
        "eval_return": float(np.mean(out_ev[:episodes])),
        "return_std": float(np.std(out_ret[:episodes])),
        "episodes": episodes,
        **({"success_rate": float(np.mean(out_success[:episodes]))} if out_success else {}),
    }
