"""Boolean operations on B-rep solids that return one valid solid or say why not.

OCCT booleans can fail outright or return an invalid or multi-solid shape.
Every boolean of the kernel goes through here, so a failure becomes a
:class:`GeometryError` naming the part being built (house style rule 8).
"""

from __future__ import annotations

from collections.abc import Sequence

import build123d as bd
from OCP.BRepOffset import BRepOffset_Skin
from OCP.BRepOffsetAPI import BRepOffsetAPI_MakeOffsetShape
from OCP.GeomAbs import GeomAbs_Arc

from kernel.core.errors import GeometryError
from kernel.core.tolerances import TOLERANCES


def single_valid_solid(shape: bd.Shape, what: str) -> bd.Solid:
    """Return the one valid solid of ``shape``.

    Parameters
    ----------
    shape : build123d.Shape
        Result of a boolean.
    what : str
        Name of the part, for the error message, e.g. ``"hinge part A"``.

    Raises
    ------
    GeometryError
        ``shape`` holds no solid, several disconnected solids, or an invalid one.
    """
    solids = shape.solids()
    if len(solids) != 1:
        raise GeometryError(
            f"{what}: expected one connected solid, got {len(solids)}; "
            "check that every feature touches the body it belongs to"
        )
    solid = solids[0]
    if not solid.is_valid:
        raise GeometryError(f"{what}: OCCT reports the solid invalid; try a larger clearance")
    return solid


def fuse_solids(solids: Sequence[bd.Solid], what: str) -> bd.Solid:
    """Fuse ``solids`` in one batched OCCT boolean into one valid solid.

    A single ``BRepAlgoAPI_Fuse`` with many tools avoids the slowdown of
    fusing in a loop (CadQuery #183). Coplanar faces are merged afterwards.
    """
    first, *rest = solids
    try:
        fused = first.fuse(*rest).clean() if rest else first
    except Exception as err:  # OCP raises Standard_Failure subclasses
        raise GeometryError(f"{what}: OCCT fuse failed ({err}); try a larger clearance") from err
    return single_valid_solid(fused, what)


def cut_to_pieces(base: bd.Solid, tools: Sequence[bd.Solid], what: str) -> list[bd.Solid]:
    """Subtract all ``tools`` from ``base``; the valid pieces left (maybe none, maybe several)."""
    try:
        pieces = base.cut(*tools).solids() if tools else [base]
    except Exception as err:  # OCP raises Standard_Failure subclasses
        raise GeometryError(f"{what}: OCCT cut failed ({err})") from err
    if not all(piece.is_valid for piece in pieces):
        raise GeometryError(f"{what}: OCCT left an invalid piece")
    return list(pieces)


def offset_solid(solid: bd.Solid, distance: float, what: str) -> bd.Solid:
    """``solid`` grown by ``distance`` (mm) with rounded edges (OCCT offset).

    Raises
    ------
    GeometryError
        OCCT can't offset this solid (common for fused, detailed parts).
    """
    maker = BRepOffsetAPI_MakeOffsetShape()
    try:
        maker.PerformByJoin(solid.wrapped, distance, TOLERANCES.distance, BRepOffset_Skin, False, False, GeomAbs_Arc)
        grown = bd.Shape.cast(maker.Shape()) if maker.IsDone() else None
    except Exception as err:  # OCP raises Standard_Failure subclasses
        raise GeometryError(f"{what}: OCCT can't offset it by {distance} mm ({err})") from err
    if grown is None:
        raise GeometryError(f"{what}: OCCT can't offset it by {distance} mm")
    return single_valid_solid(grown, what)


def cut_solids(base: bd.Solid, tools: Sequence[bd.Solid], what: str) -> bd.Solid:
    """Subtract all ``tools`` from ``base`` in one OCCT boolean; one valid solid."""
    if not tools:
        return base
    try:
        result = base.cut(*tools).clean()
    except Exception as err:  # OCP raises Standard_Failure subclasses
        raise GeometryError(f"{what}: OCCT cut failed ({err}); try a larger clearance") from err
    return single_valid_solid(result, what)
