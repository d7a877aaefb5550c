"""Property tests: random valid specs keep the invariants the shipped robots keep."""

from __future__ import annotations

import numpy as np
from _robots_common import assert_invariants
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from morphogen import build
from morphogen.build.check import simulate
from morphogen.spec import validate_mapping

FAST = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def links(draw, prefix: str, max_links: int = 3):
    """A chain of 1..max_links links, each with 0..2 hinges (at least one hinge overall)."""
    count = draw(st.integers(1, max_links))
    chain = []
    for i in range(count):
        n_joints = draw(st.integers(1 if i == 0 else 0, 2))
        joints = [
            {
                "name": f"{prefix}{i}_{k}",
                "axis": list(axis),
                "range": [-draw(st.integers(5, 60)), draw(st.integers(5, 60))],
            }
            for k, axis in enumerate(draw(st.permutations([(0, 0, 1), (1, 0, 0), (0, 1, 0)]))[:n_joints])
        ]
        chain.append(
            {
                "name": f"link{i}",
                "length": draw(st.floats(0.05, 0.3)),
                "radius": draw(st.floats(0.01, 0.04)),
                "pitch": draw(st.floats(0.0, 80.0)),
                "joints": joints,
            }
        )
    return chain


@st.composite
def walkers(draw):
    kind = draw(st.sampled_from(["centipede", "worm", "hybrid"]))
    segment = {
        "length": draw(st.floats(0.1, 0.3)),
        "radius": draw(st.floats(0.03, 0.08)),
        "shape": draw(st.sampled_from(["capsule", "box"])),
    }
    spec = {"name": "walker", "kind": kind, "segment": segment}
    if kind != "worm":
        spec["leg"] = {"links": draw(links("j"))}
    if kind == "hybrid":
        spec |= {
            "worm_segments": draw(st.integers(1, 4)),
            "legged_segments": draw(st.integers(1, 4)),
            "worm_segment": segment,
        }
    else:
        spec["segments"] = draw(st.integers(2 if kind == "worm" else 1, 8))
    return spec


@st.composite
def claws(draw):
    return {
        "name": "claw",
        "kind": "claw",
        "fingers": draw(st.integers(1, 8)),
        "finger": {"links": draw(links("f", 3))},
    }


def _build(mapping):
    return build(validate_mapping(mapping, "<generated>"))


@FAST
@given(st.one_of(walkers(), claws()))
def test_random_specs_keep_the_invariants(mapping):
    robot = _build(mapping)
    assert_invariants(robot)
    assert _build(mapping).xml == robot.xml


@FAST
@given(st.one_of(walkers(), claws()), st.integers(0, 2**31 - 1))
def test_random_specs_simulate_without_nan(mapping, seed):
    _, data = simulate(_build(mapping), 0.5, np.random.default_rng(seed))
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))
    assert [int(w.number) for w in data.warning] == [0] * len(data.warning)
