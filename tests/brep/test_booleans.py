"""Booleans return one valid solid or a GeometryError that says why."""

from __future__ import annotations

import build123d as bd
import pytest

from kernel.brep.booleans import cut_solids, fuse_solids
from kernel.core.errors import GeometryError


def _cube(size: float, x: float = 0.0) -> bd.Solid:
    return bd.Solid.make_box(size, size, size).moved(bd.Location((x, 0, 0)))


def test_fuse_of_overlapping_cubes_has_the_union_volume():
    fused = fuse_solids([_cube(2), _cube(2, x=1)], "two cubes")
    assert fused.is_valid
    assert fused.volume == pytest.approx(3 * 2 * 2, rel=1e-9)


def test_fuse_of_disjoint_cubes_is_refused():
    with pytest.raises(GeometryError, match="expected one connected solid, got 2"):
        fuse_solids([_cube(1), _cube(1, x=5)], "two cubes")


def test_cut_that_splits_a_bar_is_refused():
    bar = bd.Solid.make_box(10, 1, 1)
    slab = bd.Solid.make_box(1, 3, 3).moved(bd.Location((4.5, -1, -1)))
    with pytest.raises(GeometryError, match="bar"):
        cut_solids(bar, [slab], "bar")


def test_cut_without_tools_returns_the_base():
    base = _cube(1)
    assert cut_solids(base, [], "cube") is base
