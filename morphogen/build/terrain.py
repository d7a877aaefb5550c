"""Seeded terrains for locomotion: a heightfield laid over the scene's floor.

Terrain varies along x only (the walking direction), so the heightfield needs just two rows
and collision stays cheap. x < FLAT_UNTIL is flat at z = 0, where every walker starts.
"""

from __future__ import annotations

import mujoco
import numpy as np

FLAT_UNTIL = 0.5  # m: the start area is flat, so the home keyframe fits every terrain
X_RANGE = (-2.0, 10.0)  # m covered by the heightfield
Y_HALF = 3.0  # m
RESOLUTION = 0.02  # m per heightfield column
TERRAINS = ("flat", "frozen", "ridged", "gap", "stepped")


def _ridged(x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Bumps across the path, 0.3-0.5 m apart, 2-5 cm high."""
    z = np.zeros_like(x)
    start = FLAT_UNTIL
    while start < x[-1]:
        length, height = rng.uniform(0.3, 0.5), rng.uniform(0.02, 0.05)
        inside = (x >= start) & (x < start + length)
        z[inside] = height * np.sin(np.pi * (x[inside] - start) / length) ** 2
        start += length
    return z


def _stepped(x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Flat blocks 0.3-0.6 m long, each 2-5 cm up or down from the last (within [-0.1, 0.2])."""
    z = np.zeros_like(x)
    start, level = FLAT_UNTIL, 0.0
    while start < x[-1]:
        length = rng.uniform(0.3, 0.6)
        level = float(np.clip(level + rng.choice([-1, 1]) * rng.uniform(0.02, 0.05), -0.1, 0.2))
        z[x >= start] = level
        start += length
    return z


def _gap(x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Trenches 8-15 cm wide and 0.3 m deep, every 0.4-0.8 m."""
    z = np.zeros_like(x)
    start = FLAT_UNTIL + rng.uniform(0.0, 0.3)
    while start < x[-1]:
        width = rng.uniform(0.08, 0.15)
        z[(x >= start) & (x < start + width)] = -0.3
        start += width + rng.uniform(0.4, 0.8)
    return z


_PROFILES = {"ridged": _ridged, "stepped": _stepped, "gap": _gap}


def terrain_profile(kind: str, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(x [ncol], z [ncol]): the terrain height along the walking direction."""
    x = np.arange(X_RANGE[0], X_RANGE[1] + 1e-9, RESOLUTION)
    return x, _PROFILES[kind](x, np.random.default_rng(seed))


def add_terrain(mjspec: mujoco.MjSpec, kind: str, friction: float, seed: int = 0) -> None:
    """Give the scene's floor `friction` (and priority, so robot geoms' friction does not win),
    and for non-flat kinds lay a heightfield over it. Mutates `mjspec`."""
    if kind not in TERRAINS:
        raise ValueError(f"unknown terrain {kind!r}; valid: {TERRAINS}")
    floor = mjspec.geom("floor")
    floor.friction = [friction, 0.005, 0.0001]
    floor.priority = 1  # MuJoCo uses the higher-priority geom's friction in a contact
    if kind in ("flat", "frozen"):
        return
    x, z = terrain_profile(kind, seed)
    zmin, zmax = float(z.min()), float(z.max())
    span = max(zmax - zmin, 1e-3)
    heights = np.tile((z - zmin) / span, 2)  # two identical rows (y), ncol columns (x)
    half_x = (x[-1] - x[0]) / 2
    mjspec.add_hfield(
        name="terrain", size=[half_x, Y_HALF, span, 0.1], nrow=2, ncol=len(x), userdata=heights.tolist()
    )
    mjspec.worldbody.add_geom(
        name="terrain",
        type=mujoco.mjtGeom.mjGEOM_HFIELD,
        hfieldname="terrain",
        pos=[x[0] + half_x, 0, zmin],
        friction=[friction, 0.005, 0.0001],
        priority=1,
        material="grid",
        contype=floor.contype,
        conaffinity=floor.conaffinity,
    )
    floor.pos = [0, 0, zmin - 0.01]  # keep the plane as a visual ground below the trenches
