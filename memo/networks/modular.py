"""The MeMo modular policy: a master emitting one latent chunk per module, and per-type module
networks shared by every instance of the type.

Shapes (B batch, L modules, J joints = act_dim, D master_dim, G global_dim, Q local_dim,
H module hidden width; for one type: M its modules, S its joint slots):
    obs [B, obs_dim] (or its global part [B, G], cfg.master_input) -> master [B, L, D]
    slot k of a type is an MLP [chunk ; local obs of joint k] -> H -> H -> 1, shared by every
    module of the type. Computed per type, without ever building the [B, J, D+Q] input:
      layer 1 = W_chunk @ chunk + W_local @ local + b, split because the chunk part is the same
        input for all S slots of a module: one GEMM [B*M, D] @ [D, S*H] gives every slot at
        once (the chunk is not copied S times), the local part is a bmm over slots
      layers 2.. = bmm over slots, [S, B*M, H] @ [S, H, H']
    -> per-type means [B, M*S], put back in joint order by one precomputed permutation -> [B, J]
"""

from __future__ import annotations

import math
from contextlib import contextmanager

import torch
from torch import nn

from memo.networks.config import PolicyConfig
from memo.networks.mlp import FrozenMLP, mlp
from memo.networks.module_stack import ModuleStack, ModuleStackSpec, stack_forward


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


def _layer_params(net: SlotNets) -> list[nn.Parameter]:
    """W_1, b_1, ..., W_n, b_n of one type's slot networks (ModuleStack's weight order)."""
    return [p for w, b in zip(net.weights, net.biases, strict=True) for p in (w, b)]


# Buffers that checkpoints written before the per-type forward (policy config format 1) hold.
_FORMAT_1_BUFFERS = ("local_index", "joint_module", "joint_net")


class ModularPolicy(nn.Module):
    """Master MLP + shared per-type module MLPs + critic MLP. The master and the critic read the
    whole observation or its global part (cfg.master_input / cfg.critic_input)."""

    # False (see reference_forward()): every forward in plain torch ops, bit for bit this
    # project's computation before the fused module stack.
    fused = True

    def __init__(self, cfg: PolicyConfig):
        super().__init__()
        self.cfg = cfg
        part, struct = cfg.partition, cfg.structure
        if struct.n_joints != cfg.act_dim or struct.size != cfg.obs_dim:
            raise ValueError(
                f"partition gives {struct.n_joints} joints / obs {struct.size}, "
                f"config says act {cfg.act_dim} / obs {cfg.obs_dim}"
            )
        d, n_mod = cfg.master_dim, len(part.modules)
        self.n_modules, self.master_dim = n_mod, d
        # The std PPO trains this policy with on its master output (cfg.master_noise; 0: none).
        self.master_noise = float(cfg.master_noise)
        self._master_cols = None if cfg.master_input == "full" else struct.global_slice
        self._critic_cols = None if cfg.critic_input == "full" else struct.global_slice
        master_in = struct.size if cfg.master_input == "full" else struct.global_dim
        critic_in = struct.size if cfg.critic_input == "full" else struct.global_dim
        self.master = mlp([master_in, d, n_mod * d], out_gain=math.sqrt(2), act_out=True)
        sizes = [d + struct.local_dim, *cfg.module_hidden, 1]
        groups = struct.type_groups()
        self.types = [g.type for g in groups]  # fixed order: index into the concatenated slot nets
        if set(self.types) != set(part.types):
            raise ValueError(
                f"observation structure types {self.types} != partition types {list(part.types)}"
            )
        self.modules_by_type = nn.ModuleDict({g.type: SlotNets(g.joint_ids.shape[1], sizes) for g in groups})
        # Per-type index tensors for the forward, read from the observation structure (derived
        # from the partition, so not saved): _modules_i [M] module ids of type i; _local_i
        # [M*S*Q] obs columns of the local parts of its (module, slot)s in that order;
        # _joint_order [J] undoes the type grouping of the action columns.
        for i, g in enumerate(groups):
            self.register_buffer(f"_modules_{i}", torch.as_tensor(g.module_ids), persistent=False)
            self.register_buffer(
                f"_local_{i}", torch.as_tensor(g.local_columns.reshape(-1)), persistent=False
            )
        grouped = torch.cat([torch.as_tensor(g.joint_ids.reshape(-1)) for g in groups])
        order = torch.empty_like(grouped)
        order[grouped] = torch.arange(len(grouped))
        self.register_buffer("_joint_order", order, persistent=False)
        self.stack = ModuleStackSpec(
            n_modules=n_mod,
            module_ids=[torch.as_tensor(g.module_ids) for g in groups],
            local_columns=[torch.as_tensor(g.local_columns) for g in groups],
            grouped_joints=grouped,
            n_layers=len(sizes) - 1,
        )
        self.critic = mlp([critic_in, d, d, 1], out_gain=1.0)
        self.log_std = nn.Parameter(torch.full((cfg.act_dim,), float(cfg.log_std_init)))

    def load_state_dict(self, state_dict, strict: bool = True, assign: bool = False):
        """As nn.Module's, also reading checkpoints of format 1 (their index buffers are
        derived from the partition now, and not saved)."""
        state = {k: v for k, v in state_dict.items() if k not in _FORMAT_1_BUFFERS}
        return super().load_state_dict(state, strict=strict, assign=assign)

    # -- the two halves ---------------------------------------------------------------------
    def master_output(self, obs: torch.Tensor) -> torch.Tensor:
        """obs [B, obs_dim] -> latent chunks [B, L, D] (after the master's final Tanh)."""
        x = obs if self._master_cols is None else obs[:, self._master_cols]
        return self.master(x).view(-1, self.n_modules, self.master_dim)

    def modules_output(self, obs: torch.Tensor, chunks: torch.Tensor) -> torch.Tensor:
        """obs [B, obs_dim], chunks [B, L, D] -> action mean [B, J] (memo.networks.module_stack:
        one autograd node; modules_output_reference computes the same in plain torch ops)."""
        if not ModularPolicy.fused or obs.requires_grad:  # the stack gives no d/d obs
            return self.modules_output_reference(obs, chunks)
        return ModuleStack.apply(chunks, obs, self.stack, *self._stack_weights())

    def _stack_weights(self) -> list[nn.Parameter]:
        return [p for t in self.types for p in _layer_params(self.modules_by_type[t])]

    def modules_output_reference(self, obs: torch.Tensor, chunks: torch.Tensor) -> torch.Tensor:
        """modules_output in plain torch ops, differentiated by autograd: the definition."""
        B, D = obs.shape[0], self.master_dim
        means = []
        for i, t in enumerate(self.types):
            net = self.modules_by_type[t]
            w0, b0 = net.weights[0], net.biases[0]  # [S, D+Q, H], [S, 1, H]
            S, H = w0.shape[0], w0.shape[2]
            c = chunks.index_select(1, getattr(self, f"_modules_{i}")).reshape(-1, D)  # [B*M, D]
            M = c.shape[0] // B
            # chunk part of layer 1 for all S slots in one GEMM: [B*M, D] @ [D, S*H] (+ bias)
            w_chunk = w0[:, :D].transpose(0, 1).reshape(D, S * H)
            x = torch.addmm(b0.reshape(S * H), c, w_chunk).view(B * M, S, H).transpose(0, 1)
            # local part: [S, B*M, Q] @ [S, Q, H], added to the chunk part
            local = obs[:, getattr(self, f"_local_{i}")].view(B * M, S, -1).transpose(0, 1)
            x = torch.baddbmm(x, local, w0[:, D:])  # [S, B*M, H]
            if len(net.weights) > 1:  # a hidden layer (a one-layer module is linear)
                x = torch.tanh(x)
            for layer in range(1, len(net.weights)):
                x = torch.baddbmm(net.biases[layer], x, net.weights[layer])  # [S, B*M, out]
                if layer < len(net.weights) - 1:
                    x = torch.tanh(x)
            means.append(x.view(S, B, M).permute(1, 2, 0).reshape(B, M * S))  # (module, slot) order
        return torch.cat(means, dim=1).index_select(1, self._joint_order)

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
        x = obs if self._critic_cols is None else obs[:, self._critic_cols]
        return self.critic(x).squeeze(-1)

    def rollout_actor(self, rows: int, noise_std: float = 0.0, generator: torch.Generator | None = None):
        """The actor as it is now, for the rollout's per-step forwards: obs [rows, obs_dim] ->
        mean (into out). The master runs as a FrozenMLP (as the MLP policy's actor does) and the
        module stack without autograd: the values of action_mean to float rounding. With
        noise_std > 0, each call adds a fresh draw of N(0, noise_std^2) [rows, L, D] from
        `generator` to the master output, as action_mean(obs, noise_std, generator) does."""
        if not ModularPolicy.fused:

            def reference_actor(obs: torch.Tensor, out: torch.Tensor | None = None) -> torch.Tensor:
                mean = self.action_mean(obs, noise_std, generator) if noise_std > 0 else self.action_mean(obs)
                return mean if out is None else out.copy_(mean)

            return reference_actor
        master = FrozenMLP(self.master, rows)
        weights = tuple(p.detach() for p in self._stack_weights())
        cols, shape = self._master_cols, (rows, self.n_modules, self.master_dim)
        eps = torch.empty(shape) if noise_std > 0 else None

        def actor(obs: torch.Tensor, out: torch.Tensor | None = None) -> torch.Tensor:
            chunks = master(obs if cols is None else obs[:, cols]).view(shape)
            if eps is not None:  # into the master's own output buffer: it is rewritten each call
                chunks.add_(eps.normal_(generator=generator).mul_(noise_std))
            mean = stack_forward(chunks, obs, self.stack, weights)[0]
            return mean if out is None else out.copy_(mean)

        return actor

    def module_parameters(self, type_name: str) -> list[nn.Parameter]:
        """Every tensor of one type's networks: shared by all its instances."""
        return list(self.modules_by_type[type_name].parameters())


@contextmanager
def reference_forward():
    """Within it, every ModularPolicy computes in plain torch ops (modules_output_reference,
    action_mean in the rollout): the computation before the fused module stack, bit for bit.
    The replays of recorded runs use it; benchmarks/train_speed.py times both."""
    before = ModularPolicy.fused
    ModularPolicy.fused = False
    try:
        yield
    finally:
        ModularPolicy.fused = before
