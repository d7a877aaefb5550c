"""A MetaMorph-style transformer policy (Gupta et al., ICLR 2022): one token per module.

Tokens (B batch, L modules, d embedding width):
    token 0       the root: the observation's global part [G] -> Linear -> d
    token 1 + m   module m (partition order): its joints' local parts, slot by slot [S_t * Q]
                  -> Linear of its type -> d
    every token  + type_embed[its type] + pos_embed[its position] (+ depth_embed[its depth in
                  the module tree, from the partition and the MJCF body tree])
    -> a TransformerEncoder (post-norm, ReLU feed-forward, no dropout) over the L + 1 tokens
    -> module m's token through its type's decoder (tanh MLP d -> 64 -> S_t) = its joints' means
The position of a token is its index in partition order (the robot's build order: a
centipede's front segments come first on every length), the depth its distance from the root
in the module tree. The critic is an MLP over the observation (cfg.critic_input), as the
modular policy's; on a transfer it is trained fresh.

Sizes: the paper's are d = 128, 5 layers, 2 heads, feed-forward 1024; the defaults here are
smaller for 2 CPU cores (docs/BASELINES.md) and the paper's are a config away
(PolicyConfig.extra["metamorph"]).
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn

from memo.networks.config import PolicyConfig
from memo.networks.graph import ROOT, BodyGraphPolicy, graph_of
from memo.networks.mlp import mlp

METAMORPH_DEFAULTS = {"dim": 64, "layers": 3, "heads": 2, "feedforward": 256, "decoder_hidden": 64}
METAMORPH_PAPER = {"dim": 128, "layers": 5, "heads": 2, "feedforward": 1024, "decoder_hidden": 64}
MAX_DEPTH = 64  # rows of depth_embed (the tree builder allows 128 segments in a row: clipped)


def module_depths(module_parent: list[int]) -> list[int]:
    """Depth of each module in the module tree (a module under the root: 1)."""
    depth: list[int] = []
    for p in module_parent:  # a parent precedes its children in partition order
        depth.append(1 if p < 0 else depth[p] + 1)
    return depth


class MetaMorphPolicy(BodyGraphPolicy):
    """Transformer actor over module tokens + MLP critic (see the module docstring)."""

    def __init__(self, cfg: PolicyConfig):
        super().__init__()
        self.cfg = cfg
        struct = cfg.structure
        if struct.n_joints != cfg.act_dim or struct.size != cfg.obs_dim:
            raise ValueError(
                f"structure gives act {struct.n_joints} / obs {struct.size}, config {cfg.act_dim} / {cfg.obs_dim}"
            )
        sizes = {**METAMORPH_DEFAULTS, **cfg.extra.get("metamorph", {})}
        d = self.dim = int(sizes["dim"])
        groups = struct.type_groups()
        self.types = [g.type for g in groups]
        n_tokens = 1 + len(struct.modules)
        self.embed = nn.ModuleDict({ROOT: self._linear(struct.global_dim, d)})
        for g in groups:
            self.embed[g.type] = self._linear(g.local_columns[0].size, d)  # S_t * Q inputs
        self.type_embed = nn.ParameterDict(
            {t: nn.Parameter(torch.randn(d) * 0.02) for t in [ROOT, *self.types]}
        )
        self.pos_embed = nn.Parameter(torch.randn(n_tokens, d) * 0.02)
        self.depth_embed = nn.Parameter(torch.randn(MAX_DEPTH, d) * 0.02)
        layer = nn.TransformerEncoderLayer(
            d, int(sizes["heads"]), int(sizes["feedforward"]), dropout=0.0, batch_first=True
        )
        self.encoder = nn.TransformerEncoder(layer, int(sizes["layers"]), enable_nested_tensor=False)
        self.decoders = nn.ModuleDict(
            {
                g.type: mlp([d, int(sizes["decoder_hidden"]), g.joint_ids.shape[1]], out_gain=0.01)
                for g in groups
            }
        )
        critic_in = struct.size if cfg.critic_input == "full" else struct.global_dim
        self._critic_cols = None if cfg.critic_input == "full" else struct.global_slice
        self.critic = mlp([critic_in, *cfg.hidden, 1], out_gain=1.0)
        self.log_std = nn.Parameter(torch.full((cfg.act_dim,), float(cfg.log_std_init)))

        # Index buffers (derived from the config, not saved).
        depth = [0] + module_depths(graph_of(cfg)["module_parent"])
        self.register_buffer("_depth", torch.as_tensor(np.minimum(depth, MAX_DEPTH - 1)), persistent=False)
        token_order = np.concatenate([[0], *[g.module_ids + 1 for g in groups]])
        inverse = np.empty_like(token_order)
        inverse[token_order] = np.arange(n_tokens)
        self.register_buffer("_token_order", torch.as_tensor(inverse), persistent=False)
        grouped = np.concatenate([g.joint_ids.reshape(-1) for g in groups])
        joint_order = np.empty_like(grouped)
        joint_order[grouped] = np.arange(len(grouped))
        self.register_buffer("_joint_order", torch.as_tensor(joint_order), persistent=False)
        for i, g in enumerate(groups):
            self.register_buffer(f"_tokens_{i}", torch.as_tensor(g.module_ids + 1), persistent=False)
            self.register_buffer(f"_cols_{i}", torch.as_tensor(g.local_columns.reshape(-1)), persistent=False)
        self._global_cols = torch.as_tensor(struct.global_columns)

    @staticmethod
    def _linear(a: int, b: int) -> nn.Linear:
        lin = nn.Linear(a, b)
        nn.init.orthogonal_(lin.weight, math.sqrt(2))
        nn.init.zeros_(lin.bias)
        return lin

    def tokens(self, obs: torch.Tensor) -> torch.Tensor:
        """obs [B, obs_dim] -> encoded tokens [B, 1 + L, d]."""
        B = obs.shape[0]
        parts = [(self.embed[ROOT](obs[:, self._global_cols]) + self.type_embed[ROOT])[:, None]]
        for i, t in enumerate(self.types):
            n = len(getattr(self, f"_tokens_{i}"))
            x = obs[:, getattr(self, f"_cols_{i}")].view(B, n, -1)  # [B, M_t, S_t * Q]
            parts.append(self.embed[t](x) + self.type_embed[t])
        x = torch.cat(parts, dim=1).index_select(1, self._token_order)
        x = x + self.pos_embed + self.depth_embed.index_select(0, self._depth)
        return self.encoder(x)

    def action_mean(self, obs: torch.Tensor) -> torch.Tensor:
        z = self.tokens(obs)
        B = obs.shape[0]
        means = [
            self.decoders[t](z.index_select(1, getattr(self, f"_tokens_{i}"))).reshape(
                B, -1
            )  # (module, slot)
            for i, t in enumerate(self.types)
        ]
        return torch.cat(means, dim=1).index_select(1, self._joint_order)

    # -- transfer ----------------------------------------------------------------------------
    def transfer_groups(self) -> tuple[dict[str, tuple[str, ...]], dict[str, tuple[str, ...]]]:
        """What a transfer loads by name (memo.transfer.load_groups), as state-dict keys
        (a name ending in "." stands for every key under it):
        (per token type: its input embedding, type embedding and, for a module type, decoder;
        the networks every token shares: the encoder layers and the depth embedding).
        pos_embed is loaded in part (load_partial); the critic starts fresh."""
        typed = {t: (f"embed.{t}.", f"type_embed.{t}", f"decoders.{t}.") for t in [ROOT, *self.types]}
        return typed, {"encoder": ("encoder.",), "depth_embed": ("depth_embed",)}

    def load_partial(self, src_state: dict) -> list[str]:
        """The source's position embeddings for the positions both robots have; the target's
        further positions keep their fresh initialisation. Returns what was loaded."""
        src = src_state.get("pos_embed")
        if src is None or src.shape[1] != self.pos_embed.shape[1]:
            return []
        n = min(src.shape[0], self.pos_embed.shape[0])
        with torch.no_grad():
            self.pos_embed[:n] = src[:n]
        return [f"pos_embed[:{n}]"]
