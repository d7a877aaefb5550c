import pytest
import torch

import morphogen
from memo.errors import RunError
from memo.networks import PolicyConfig, build_policy
from memo.normalize import RunningNorm
from memo.transfer import load_modules, shared_types, transfer_normalizer


def _cfg(path, d=16):
    part = morphogen.build_file(path).partition
    n = len(part.joints)
    return PolicyConfig(
        kind="modular",
        obs_dim=7 + 14 * n,
        act_dim=n,
        master_dim=d,
        partition=part.to_dict(),
        structure={"global_dim": 7, "local_dim": 14},
    )


def test_transfer_loads_exactly_the_shared_types():
    src, dst = _cfg("robots/centipede-6.yaml"), _cfg("robots/hybrid-6.yaml")
    torch.manual_seed(0)
    src_policy = build_policy(src)
    torch.manual_seed(1)
    dst_policy = build_policy(dst)
    before = {k: v.clone() for k, v in dst_policy.state_dict().items()}
    load, missing = shared_types(src, dst, train_missing=False)
    assert sorted(load) == ["leg", "segment"] and missing == []
    load_modules(dst_policy, src_policy.state_dict(), load, freeze=True)
    for k, v in dst_policy.state_dict().items():
        if k.startswith("modules_by_type."):
            assert torch.equal(v, src_policy.state_dict()[k])
        else:
            assert torch.equal(v, before[k])  # master, critic, log-std untouched
    assert not any(p.requires_grad for p in dst_policy.modules_by_type.parameters())
    assert all(p.requires_grad for p in dst_policy.master.parameters())


def test_missing_type_is_an_error_unless_asked():
    src, dst = _cfg("robots/worm-6.yaml"), _cfg("robots/centipede-6.yaml")
    with pytest.raises(RunError, match="leg"):
        shared_types(src, dst, train_missing=False)
    load, missing = shared_types(src, dst, train_missing=True)
    assert load == ["segment"] and missing == ["leg"]


def test_transfer_normalizer_pools_local_stats_and_freezes_them():
    src, dst = _cfg("robots/centipede-6.yaml"), _cfg("robots/centipede-12.yaml")
    norm = RunningNorm(src.obs_dim)
    norm.update(torch.randn(500, src.obs_dim).numpy() * 3 + 2)
    new = transfer_normalizer(norm, src, dst, ["leg", "segment"], freeze=True)
    assert not new.update_mask[7:].any() and new.update_mask[:7].all()
    assert abs(new.mean[7:].mean() - 2) < 0.3 and (new.mean[:7] == 0).all()
