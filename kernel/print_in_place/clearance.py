"""Clearance and interference between two solids: the checks every joint must pass.

Distances come from OCCT's exact ``BRepExtrema_DistShapeShape`` and common
volumes from an OCCT boolean, never from a tessellation.
"""

from __future__ import annotations

import build123d as bd

from kernel.core.tolerances import TOLERANCES


def minimum_distance(first: bd.Shape, second: bd.Shape) -> float:
    """Smallest distance between two shapes, in mm (0 when they touch or overlap)."""
    return float(first.distance_to(second))


def common_volume(first: bd.Shape, second: bd.Shape) -> float:
    """Volume of the intersection of two solids, in mm^3 (0 when disjoint)."""
    common = first.intersect(second)
    if common is None:
        return 0.0
    pieces = common if isinstance(common, bd.ShapeList) else [common]
    return float(sum(solid.volume for piece in pieces for solid in piece.solids()))


def interferes(first: bd.Shape, second: bd.Shape) -> bool:
    """True when the solids share more than ``TOLERANCES.interference_volume`` mm^3."""
    return common_volume(first, second) > TOLERANCES.interference_volume
