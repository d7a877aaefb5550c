"""The flat MLP actor-critic (the expert and the RL-from-scratch baseline)."""

from __future__ import annotations

import math

import torch
from torch import nn

from memo.networks.config import PolicyConfig


def mlp(sizes: list[int], out_gain: float = 1.0, act_out: bool = False) -> nn.Sequential:
    """Tanh MLP with orthogonal init (gain sqrt 2 hidden, `out_gain` last), zero biases."""
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:], strict=True)):
        last = i == len(sizes) - 2
        lin = nn.Linear(a, b)
        nn.init.orthogonal_(lin.weight, out_gain if last else math.sqrt(2))
        nn.init.zeros_(lin.bias)
        layers.append(lin)
        if not last or act_out:
            layers.append(nn.Tanh())
    return nn.Sequential(*layers)


class MLPPolicy(nn.Module):
    """actor: obs [B, obs_dim] -> mean [B, act_dim]; critic: obs -> value [B]."""

    def __init__(self, cfg: PolicyConfig):
        super().__init__()
        self.cfg = cfg
        h = list(cfg.hidden)
        self.actor = mlp([cfg.obs_dim, *h, cfg.act_dim], out_gain=0.01)
        self.critic = mlp([cfg.obs_dim, *h, 1], out_gain=1.0)
        self.log_std = nn.Parameter(torch.full((cfg.act_dim,), float(cfg.log_std_init)))

    def action_mean(self, obs: torch.Tensor) -> torch.Tensor:
        return self.actor(obs)

    def value(self, obs: torch.Tensor) -> torch.Tensor:
        return self.critic(obs).squeeze(-1)
