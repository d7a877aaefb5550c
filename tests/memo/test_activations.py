"""memo.networks.activations: numpy's tanh in place of torch's, for the graph baselines."""

import torch
from torch import nn

from memo.networks import activations
from memo.networks.activations import fast_tanh, gru_cell


def test_fast_tanh_is_tanh_forward_and_backward():
    torch.manual_seed(0)
    x = (torch.randn(300, 64) * 3).requires_grad_()
    ours, ref = fast_tanh(x), torch.tanh(x)
    assert ours.dtype == torch.float32 and (ours - ref).abs().max() < 2e-7
    g = torch.randn_like(ref)
    (d_ours,) = torch.autograd.grad(ours, x, g)
    (d_ref,) = torch.autograd.grad(ref, x, g)
    assert (d_ours - d_ref).abs().max() < 1e-6
    view = x.detach().t()[::2]  # strided input, no autograd
    assert torch.allclose(fast_tanh(view), torch.tanh(view), atol=2e-7)
    with torch.no_grad():  # a tensor that requires grad, under no_grad (a rollout's parameters)
        assert torch.allclose(fast_tanh(x), ref, atol=2e-7)
    with torch.inference_mode():
        assert torch.allclose(fast_tanh(x.detach()), ref, atol=2e-7)
    x64 = x.detach().double()
    assert torch.equal(fast_tanh(x64), torch.tanh(x64))  # not float32: torch's own


def test_switch_gives_torch_tanh_bit_for_bit(monkeypatch):
    x = torch.randn(50, 7)
    monkeypatch.setattr(activations, "NUMPY_TANH", False)
    assert torch.equal(fast_tanh(x), torch.tanh(x))


def test_gru_cell_is_torch_gru_cell():
    torch.manual_seed(1)
    cell = nn.GRUCell(16, 16)
    x, h = torch.randn(40, 16, requires_grad=True), torch.randn(40, 16, requires_grad=True)
    ours, ref = gru_cell(x, h, cell), cell(x, h)
    assert (ours - ref).abs().max() < 1e-6
    g = torch.randn_like(ref)
    inputs = [x, h, *cell.parameters()]
    for a, b in zip(torch.autograd.grad(ours, inputs, g), torch.autograd.grad(ref, inputs, g), strict=True):
        assert (a - b).abs().max() < 1e-5
