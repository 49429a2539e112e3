"""Shared pytest set-up: hypothesis profiles and the test parts several files use."""

from __future__ import annotations

import os

import pytest
import trimesh
from hypothesis import HealthCheck, settings

# OCCT booleans take tens of milliseconds; a deadline would only measure the
# machine's noise. Examples are few per test and many tests sample.
settings.register_profile(
    "fabkernel",
    deadline=None,
    max_examples=int(os.environ.get("FABKERNEL_EXAMPLES", "25")),
    suppress_health_check=[HealthCheck.too_slow],
    derandomize=bool(os.environ.get("CI")),
)
settings.load_profile("fabkernel")


@pytest.fixture(scope="module")
def notched_cube() -> trimesh.Trimesh:
    """A 3 mm cube with a 1 mm slot through one side (seed 002 Fig. 1a)."""
    cube = trimesh.creation.box(extents=(3, 3, 3))
    cube.apply_translation((1.5, 1.5, 1.5))
    slot = trimesh.creation.box(extents=(1, 4, 1))
    slot.apply_translation((3, 1.5, 1.5))
    part = cube.difference(slot)
    assert part.is_watertight
    return part
