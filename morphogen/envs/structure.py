"""The observation layout as data, so `memo` never does index arithmetic of its own.

An observation vector is `[global part | joint 0 local part | joint 1 local part | ...]`, the
joints in partition order (module by module, each module in its type's slot order).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from morphogen.partition import Partition


@dataclass(frozen=True)
class ModuleSlice:
    name: str
    type: str
    joint_ids: tuple[int, ...]  # positions in partition joint order (= action order)


@dataclass(frozen=True)
class ObservationStructure:
    """Where each part of the flat observation lives.

    global_slice: obs[..., global_slice] is the global part, [global_dim].
    local_index:  obs[..., local_index] gathers every joint's local part, [n_joints, local_dim].
    modules:      for each module, which joints (rows of local_index / action columns) it owns.
    """

    size: int
    global_dim: int
    local_dim: int
    n_joints: int
    modules: tuple[ModuleSlice, ...]
    # Added by the env: names and sizes of the entries, in order (sum to global_dim / local_dim).
    global_fields: tuple[tuple[str, int], ...] = ()
    local_fields: tuple[tuple[str, int], ...] = ()

    @property
    def global_slice(self) -> slice:
        return slice(0, self.global_dim)

    @property
    def local_index(self) -> np.ndarray:
        base = self.global_dim + self.local_dim * np.arange(self.n_joints)[:, None]
        return base + np.arange(self.local_dim)[None, :]

    def joint_slice(self, joint_id: int) -> slice:
        start = self.global_dim + joint_id * self.local_dim
        return slice(start, start + self.local_dim)

    def module(self, name: str) -> ModuleSlice:
        for m in self.modules:
            if m.name == name:
                return m
        raise KeyError(f"no module named {name!r}; modules: {[m.name for m in self.modules]}")

    @classmethod
    def from_partition(
        cls,
        partition: Partition,
        global_dim: int,
        local_dim: int,
        global_fields: tuple[tuple[str, int], ...] = (),
        local_fields: tuple[tuple[str, int], ...] = (),
    ) -> ObservationStructure:
        modules, start = [], 0
        for m in partition.modules:
            ids = tuple(range(start, start + len(m.joints)))
            modules.append(ModuleSlice(name=m.name, type=m.type, joint_ids=ids))
            start += len(m.joints)
        return cls(
            size=global_dim + local_dim * start,
            global_dim=global_dim,
            local_dim=local_dim,
            n_joints=start,
            modules=tuple(modules),
            global_fields=tuple(global_fields),
            local_fields=tuple(local_fields),
        )

    def to_dict(self) -> dict:
        return {
            "size": self.size,
            "global_dim": self.global_dim,
            "local_dim": self.local_dim,
            "n_joints": self.n_joints,
            "modules": [
                {"name": m.name, "type": m.type, "joint_ids": list(m.joint_ids)} for m in self.modules
            ],
            "global_fields": [list(f) for f in self.global_fields],
            "local_fields": [list(f) for f in self.local_fields],
        }
