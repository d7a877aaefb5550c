"""The module networks of the modular policy as one autograd node with a hand-written backward.

`ModularPolicy.modules_output_reference` is the same computation in plain torch ops: the
definition the tests hold this one to (outputs and every gradient, to float rounding). This one
exists for speed: the module stack runs in every MeMo transfer, RL (Modular) run and imitation,
on minibatches of 64 rows at the reference's 32 minibatches, where autograd's per-op
bookkeeping, the zero-filled backwards of the gathers and the copies of transposed views cost
more than the arithmetic (docs/SPEED.md).

Layout, for one type (M modules of S joint slots, batch B, layer widths H_1..H_n, H_n = 1):
    chunk rows  c [B*M, D]     rows (b, m), gathered from the master output viewed as [B*L, D]
    local       x [S, B*M, Q]  slot-major, gathered from the observation
    layer 1     z_1[s] = c @ W_1[s, :D] + x[s] @ W_1[s, D:] + b_1[s]   (bmm over an expanded c)
    layer k     z_k[s] = tanh(z_{k-1}[s]) @ W_k[s] + b_k[s]             (bmm over slots)
    output      z_n [S, B*M, 1] -> [B, M*S] in (module, slot) order -> joint order
Every activation is slot-major and contiguous, so no layer copies a transposed view. The
backward needs the tanh outputs; a weight's gradient (and the inputs it needs) is computed only
if that weight requires it, so the frozen modules of a transfer cost their input gradient alone.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import torch
from torch.autograd.function import once_differentiable


@dataclass(frozen=True)
class TypeLayout:
    """Index tensors of one module type for a batch of B rows."""

    M: int
    S: int
    Q: int
    rows: slice  # this type's (b, m) rows in the grouped [B*L, D] chunk rows
    local_columns: torch.Tensor  # [S*M*Q]: obs columns in (slot, module, q) order


@dataclass
class ModuleStackSpec:
    """What the forward needs besides the weights, derived from the observation structure.

    module_ids[i] [M_i] the modules of type i; local_columns[i] [M_i, S_i, Q] their joints'
    local observation columns; grouped_joints [J] the joint ids in (type, module, slot) order.
    """

    n_modules: int
    module_ids: list[torch.Tensor]
    local_columns: list[torch.Tensor]
    grouped_joints: torch.Tensor
    n_layers: int
    joint_order: torch.Tensor = field(init=False)  # [J]: grouped position of each joint
    _layouts: dict[int, tuple] = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self):
        self.joint_order = torch.empty_like(self.grouped_joints)
        self.joint_order[self.grouped_joints] = torch.arange(len(self.grouped_joints))

    def layouts(self, B: int) -> tuple[torch.Tensor, torch.Tensor, list[TypeLayout]]:
        """For a batch of B rows (built once per batch size): grouped_rows [B*L], the row b*L + m
        of the master output viewed as [B*L, D] for each (type, b, m) in that order; its
        inverse permutation; and the per-type layouts (one gather then puts every type's chunk
        rows in one contiguous block, and one gather in the backward puts their gradients back)."""
        if B not in self._layouts:
            blocks, layouts, start = [], [], 0
            for ids, cols in zip(self.module_ids, self.local_columns, strict=True):
                M, S, Q = cols.shape
                blocks.append((torch.arange(B)[:, None] * self.n_modules + ids[None, :]).reshape(-1))
                rows = slice(start, start + B * M)
                layouts.append(TypeLayout(M, S, Q, rows, cols.permute(1, 0, 2).reshape(-1)))
                start += B * M
            grouped = torch.cat(blocks)
            inverse = torch.empty_like(grouped)
            inverse[grouped] = torch.arange(len(grouped))
            self._layouts[B] = (grouped, inverse, layouts)
        return self._layouts[B]

    def per_type(self, flat: tuple) -> list[tuple]:
        """The flat weight tuple (or one like it) cut into one (W_1, b_1, ..., W_n, b_n) per type."""
        n = 2 * self.n_layers
        return [flat[i : i + n] for i in range(0, len(flat), n)]


def stack_forward(chunks, obs, spec: ModuleStackSpec, weights) -> tuple[torch.Tensor, list]:
    """ModuleStack's forward without autograd: (mean [B, J], what the backward needs)."""
    B, L, D = chunks.shape
    grouped_rows, _, layouts = spec.layouts(B)
    rows = chunks.reshape(B * L, D).index_select(0, grouped_rows)
    outs, saved = [], []
    for t, w in zip(layouts, spec.per_type(weights), strict=True):
        c = rows[t.rows]
        x = obs.index_select(1, t.local_columns).view(B, t.S, t.M * t.Q).transpose(0, 1)
        x = x.reshape(t.S, B * t.M, t.Q)
        z = torch.baddbmm(w[1], c.expand(t.S, B * t.M, D), w[0][:, :D]).baddbmm_(x, w[0][:, D:])
        acts = []
        for k in range(2, len(w), 2):
            acts.append(z.tanh_())
            z = torch.baddbmm(w[k + 1], z, w[k])
        outs.append(z.view(t.S, B, t.M).permute(1, 2, 0).reshape(B, t.M * t.S))
        saved.append((c, x, acts))
    return torch.cat(outs, dim=1).index_select(1, spec.joint_order), saved


class ModuleStack(torch.autograd.Function):
    """apply(chunks [B, L, D], obs [B, obs_dim], spec, *weights) -> action mean [B, J].

    weights: per type in spec order, W_1 [S, D+Q, H_1], b_1 [S, 1, H_1], ..., W_n, b_n.
    """

    @staticmethod
    def forward(ctx, chunks, obs, spec: ModuleStackSpec, *weights):
        mean, saved = stack_forward(chunks, obs, spec, weights)
        ctx.spec, ctx.saved, ctx.shape = spec, saved, chunks.shape
        ctx.save_for_backward(*weights)
        return mean

    @staticmethod
    @once_differentiable  # its saved activations carry no graph: a second derivative would be wrong
    def backward(ctx, grad_mean):
        spec, (B, L, D) = ctx.spec, ctx.shape
        weights = ctx.saved_tensors
        _, inverse_rows, layouts = spec.layouts(B)
        grad_rows = torch.empty(B * L, D) if ctx.needs_input_grad[0] else None  # grouped order
        grouped = grad_mean.index_select(1, spec.grouped_joints)  # (type, module, slot) columns
        grads: list[torch.Tensor | None] = []
        start = 0
        layers = zip(
            layouts, spec.per_type(weights), spec.per_type(ctx.needs_input_grad[3:]), ctx.saved, strict=True
        )
        for t, w, need, (c, x, acts) in layers:
            S, BM = t.S, B * t.M
            g = grouped[:, start : start + t.M * S].reshape(B, t.M, S).permute(2, 0, 1).reshape(S, BM, 1)
            start += t.M * S
            gw: list[torch.Tensor | None] = [None] * len(w)
            for k in range(len(w) - 2, 0, -2):  # layers n..2: input acts[k/2 - 1], weight w[k]
                h = acts[k // 2 - 1]
                gw[k] = torch.bmm(h.transpose(1, 2), g) if need[k] else None
                gw[k + 1] = g.sum(1, keepdim=True) if need[k + 1] else None
                g = torch.ops.aten.tanh_backward(torch.bmm(g, w[k].transpose(1, 2)), h)
            if need[0]:  # g is now d loss / d z_1 [S, B*M, H_1]
                gw[0] = torch.cat([torch.bmm(c.t().expand(S, D, BM), g), torch.bmm(x.transpose(1, 2), g)], 1)
            gw[1] = g.sum(1, keepdim=True) if need[1] else None
            if grad_rows is not None:
                gc = torch.mm(g[0], w[0][0, :D].t(), out=grad_rows[t.rows])
                for s in range(1, S):
                    gc.addmm_(g[s], w[0][s, :D].t())
            grads.extend(gw)
        grad_chunks = None if grad_rows is None else grad_rows.index_select(0, inverse_rows).view(B, L, D)
        return (grad_chunks, None, None, *grads)
