"""PolicyConfig: a network's full description, stored as JSON beside its checkpoint."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import torch

from morphogen.envs.structure import ObservationStructure
from morphogen.partition import Partition


@dataclass
class PolicyConfig:
    """kind: "mlp" | "modular". Sizes that do not apply to a kind are ignored by it."""

    kind: str
    obs_dim: int
    act_dim: int
    hidden: tuple[int, ...] = (64, 64)  # MLP policy and MLP critic layers
    master_dim: int = 128  # D: width of the master and of each module chunk
    module_hidden: tuple[int, ...] = (32, 32)
    log_std_init: float = 0.0
    partition: dict[str, Any] | None = None  # Partition.to_dict(), modular only
    structure: dict[str, Any] | None = None  # ObservationStructure.to_dict(), modular only
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["hidden"], d["module_hidden"] = list(self.hidden), list(self.module_hidden)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> PolicyConfig:
        d = dict(d)
        d["hidden"], d["module_hidden"] = tuple(d["hidden"]), tuple(d["module_hidden"])
        return cls(**d)

    def obs_structure(self) -> ObservationStructure:
        s = self.structure
        return ObservationStructure.from_partition(self.partition_obj(), s["global_dim"], s["local_dim"])

    def partition_obj(self) -> Partition:
        return Partition.from_dict(self.partition)


def build_policy(cfg: PolicyConfig) -> torch.nn.Module:
    """Config -> freshly initialised network (the factory every trainer goes through)."""
    from memo.networks.mlp import MLPPolicy
    from memo.networks.modular import ModularPolicy

    if cfg.kind not in ("mlp", "modular"):
        raise ValueError(f"unknown policy kind {cfg.kind!r}; expected 'mlp' or 'modular'")
    # Orthogonal init (a QR) gives other bits on another thread count: initialise on one
    # thread so a seed means the same weights on any machine and after any earlier work.
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        return MLPPolicy(cfg) if cfg.kind == "mlp" else ModularPolicy(cfg)
    finally:
        torch.set_num_threads(threads)


def save_policy_config(cfg: PolicyConfig, path: Path) -> None:
    path.write_text(json.dumps(cfg.to_dict(), indent=2) + "\n")


def load_policy(checkpoint: str | Path) -> tuple[torch.nn.Module, dict[str, Any]]:
    """Rebuild the network stored in `checkpoint` (a .pt written by memo.runs).

    Returns (policy in eval mode, the whole checkpoint dict: normaliser, step, ...).
    """
    from memo.runs import read_checkpoint

    ckpt = read_checkpoint(Path(checkpoint))
    cfg = PolicyConfig.from_dict(ckpt["policy_config"])
    policy = build_policy(cfg)
    policy.load_state_dict(ckpt["policy"])
    return policy.eval(), ckpt
