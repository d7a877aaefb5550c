"""experiments/module_steerability.py on a real (tiny) MeMo run: one median per module type,
the same numbers again (seeded), and a Jacobian that is the modules' own (zeroing the chunk's
first-layer weights makes every singular value 0)."""

import importlib.util
from pathlib import Path

import numpy as np
import torch

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("steer", ROOT / "experiments/module_steerability.py")
steer = importlib.util.module_from_spec(spec)
spec.loader.exec_module(steer)


def test_largest_singular_values_per_module_type(tiny_pretrained, tmp_path):
    res = steer.ours(tiny_pretrained)
    assert sorted(res) == ["leg", "segment"]
    assert all(len(v) == steer.DRAWS and np.median(v) > 0 for v in res.values())
    assert steer.ours(tiny_pretrained) == res

    ckpt = torch.load(tiny_pretrained / "checkpoints/best.pt", weights_only=False)
    d = ckpt["policy_config"]["master_dim"]
    for k, w in ckpt["policy"].items():
        if k.startswith("modules_by_type.") and k.endswith("weights.0"):
            w[:, :d] = 0  # the chunk's rows of the first layer ([chunk; local] input)
    torch.save(ckpt, tmp_path / "cut.pt")
    assert all(max(v) == 0 for v in steer.ours(tmp_path / "cut.pt").values())
