"""The MeMo modular policy: a master emitting one latent chunk per module, and per-type module
networks shared by every instance of the type.

Shapes (B batch, L modules, J joints = act_dim, D master_dim, G global_dim, Q local_dim):
    obs [B, obs_dim] -> global [B, G] -> master [B, L, D]
    chunk of each joint's module [B, J, D] ; joint local obs [B, J, Q] -> joint input [B, J, D+Q]
    slot MLPs, one per (type, slot), applied to all J joints at once with gathered weights
    (one batched matmul per layer for the whole robot) -> action mean [B, J]
"""

from __future__ import annotations

import math

import torch
from torch import nn

from memo.networks.config import PolicyConfig
from memo.networks.mlp import mlp


class SlotNets(nn.Module):
    """The networks of one module type: one MLP per joint slot, weights stacked over slots.

    weights[l]: [S, in_l, out_l], biases[l]: [S, 1, out_l]. Tanh hidden layers, linear output.
    """

    def __init__(self, n_slots: int, sizes: list[int]):
        super().__init__()
        self.n_slots = n_slots
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:], strict=True)):
            gain = 0.01 if i == len(sizes) - 2 else math.sqrt(2)
            w = torch.empty(n_slots, b, a)
            for s in range(n_slots):
                nn.init.orthogonal_(w[s], gain)
            self.weights.append(nn.Parameter(w.transpose(1, 2).contiguous()))
            self.biases.append(nn.Parameter(torch.zeros(n_slots, 1, b)))


class ModularPolicy(nn.Module):
    """Master MLP on the global obs + shared per-type module MLPs + critic on the global obs."""

    def __init__(self, cfg: PolicyConfig):
        super().__init__()
        self.cfg = cfg
        part, struct = cfg.partition_obj(), cfg.obs_structure()
        if struct.n_joints != cfg.act_dim or struct.size != cfg.obs_dim:
            raise ValueError(
                f"partition gives {struct.n_joints} joints / obs {struct.size}, "
                f"config says act {cfg.act_dim} / obs {cfg.obs_dim}"
            )
        d, n_mod = cfg.master_dim, len(part.modules)
        self.n_modules, self.master_dim = n_mod, d
        self.global_dim = struct.global_dim
        self.master = mlp([struct.global_dim, d, n_mod * d], out_gain=math.sqrt(2), act_out=True)
        sizes = [d + struct.local_dim, *cfg.module_hidden, 1]
        self.types = list(part.types)  # fixed order: index into the concatenated slot nets
        self.modules_by_type = nn.ModuleDict({t: SlotNets(len(part.types[t]), sizes) for t in self.types})
        self.register_buffer("local_index", torch.as_tensor(struct.local_index, dtype=torch.long))
        joint_module, joint_net = [], []
        offset = {t: sum(len(part.types[u]) for u in self.types[:i]) for i, t in enumerate(self.types)}
        for mi, m in enumerate(part.modules):
            for slot in range(len(m.joints)):
                joint_module.append(mi)
                joint_net.append(offset[m.type] + slot)
        self.register_buffer("joint_module", torch.tensor(joint_module, dtype=torch.long))
        self.register_buffer("joint_net", torch.tensor(joint_net, dtype=torch.long))
        self.critic = mlp([struct.global_dim, d, d, 1], out_gain=1.0)
        self.log_std = nn.Parameter(torch.full((cfg.act_dim,), float(cfg.log_std_init)))

    # -- the two halves ---------------------------------------------------------------------
    def master_output(self, obs: torch.Tensor) -> torch.Tensor:
        """obs [B, obs_dim] -> latent chunks [B, L, D] (after the master's final Tanh)."""
        return self.master(obs[:, : self.global_dim]).view(-1, self.n_modules, self.master_dim)

    def modules_output(self, obs: torch.Tensor, chunks: torch.Tensor) -> torch.Tensor:
        """obs [B, obs_dim], chunks [B, L, D] -> action mean [B, J]."""
        x = torch.cat([chunks[:, self.joint_module], obs[:, self.local_index]], dim=-1)  # [B, J, D+Q]
        x = x.transpose(0, 1)  # [J, B, D+Q]: joints become the bmm batch
        n_layers = len(self.modules_by_type[self.types[0]].weights)
        for layer in range(n_layers):
            w = torch.cat([self.modules_by_type[t].weights[layer] for t in self.types])[self.joint_net]
            b = torch.cat([self.modules_by_type[t].biases[layer] for t in self.types])[self.joint_net]
            x = torch.baddbmm(b, x, w)  # [J, B, out]
            if layer < n_layers - 1:
                x = torch.tanh(x)
        return x.squeeze(-1).transpose(0, 1)

    # -- the policy interface ---------------------------------------------------------------
    def action_mean(
        self,
        obs: torch.Tensor,
        noise_std: float = 0.0,
        generator: torch.Generator | None = None,
        return_master: bool = False,
    ):
        """obs [B, obs_dim] -> mean [B, J]; Gaussian noise of `noise_std` on the master output.

        return_master=True also returns the noise-free master output [B, L, D] (for penalties).
        """
        chunks = self.master_output(obs)
        noisy = chunks
        if noise_std > 0:
            eps = torch.randn(chunks.shape, generator=generator, device=chunks.device, dtype=chunks.dtype)
            noisy = chunks + noise_std * eps
        mean = self.modules_output(obs, noisy)
        return (mean, chunks) if return_master else mean

    def value(self, obs: torch.Tensor) -> torch.Tensor:
        return self.critic(obs[:, : self.global_dim]).squeeze(-1)

    def module_parameters(self, type_name: str) -> list[nn.Parameter]:
        """Every tensor of one type's networks: shared by all its instances."""
        return list(self.modules_by_type[type_name].parameters())
