"""tanh through numpy, for the body-graph baselines (docs/BASELINES.md, "Where NerveNet's time
goes").

torch 2.13's CPU tanh is slow on this project's machines: 520-800 us for a [1472, 128] float32
tensor on one thread, against numpy's 98 us and torch's own sigmoid 85-120 us (every ATen CPU
capability alike: AVX512, AVX2, DEFAULT). NerveNet takes a tanh of every node's state three
times per propagation step; with numpy's its minibatch forward + backward takes 0.92-0.97 of
the time and its rollout forward 0.88-1.00 (`benchmarks/graph_speed.py`, two runs). numpy's tanh is within
6e-8 of torch's (both about 1 ulp); the backward is torch's own `tanh_backward` of the output,
as torch.tanh's. Used by the graph baselines only: the MLP and modular policies keep
torch.tanh, so their runs stay bit for bit what they were.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

# False: fast_tanh is torch.tanh (benchmarks/graph_speed.py compares the two on one policy).
NUMPY_TANH = True


class _NumpyTanh(torch.autograd.Function):
    @staticmethod
    def forward(ctx, x: torch.Tensor) -> torch.Tensor:
        y = torch.from_numpy(np.tanh(x.detach().numpy()))
        ctx.save_for_backward(y)
        return y

    @staticmethod
    def backward(ctx, grad: torch.Tensor) -> torch.Tensor:
        (y,) = ctx.saved_tensors
        return torch.ops.aten.tanh_backward(grad, y)


def fast_tanh(x: torch.Tensor) -> torch.Tensor:
    """torch.tanh(x), computed by numpy for float32 CPU tensors (elsewhere torch's own)."""
    if not NUMPY_TANH or x.device.type != "cpu" or x.dtype != torch.float32:
        return torch.tanh(x)
    if torch.is_grad_enabled() and x.requires_grad:
        return _NumpyTanh.apply(x)
    return torch.from_numpy(np.tanh(x.detach().numpy()))  # detach: a leaf under no_grad


class FastTanh(nn.Module):
    """nn.Tanh with `fast_tanh`."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return fast_tanh(x)


def gru_cell(x: torch.Tensor, h: torch.Tensor, cell: nn.GRUCell) -> torch.Tensor:
    """`cell(x, h)` (torch's gru_cell: the same products, gates and update, its parameters),
    its candidate's tanh by `fast_tanh`."""
    gi = F.linear(x, cell.weight_ih, cell.bias_ih)
    gh = F.linear(h, cell.weight_hh, cell.bias_hh)
    i_r, i_z, i_n = gi.chunk(3, 1)
    h_r, h_z, h_n = gh.chunk(3, 1)
    reset = torch.sigmoid(i_r + h_r)
    update = torch.sigmoid(i_z + h_z)
    new = fast_tanh(i_n + reset * h_n)
    return new + update * (h - new)
