"""Fusing the pieces of a reinforced shell's B-rep (:mod:`kernel.reinforcement.brep`) into one checked solid.

The ribs are fused by one batched boolean (``BRepAlgoAPI_Fuse``, the first
rib as argument and the others as tools, in parallel), not a loop of pairwise
fuses, which re-intersects the growing result with each piece (a known OCCT
slowdown; :func:`fuse_one_by_one` is that loop, kept as the reference). The
ribs' union is then fused with the slab by a second boolean: one fuse of the
slab with all the ribs can drop the slab without an error. Since OCCT can
fail silently, the volume is checked against manifold3d's union of the
pieces' tessellations (:func:`fuse_checked`), falling back to the loop; the
result's same-domain faces are unified and it is checked valid and one solid.
Measurements: ``docs/notes/reinforcement.md``.
"""

from __future__ import annotations

import build123d as bd
from OCP.BRepAlgoAPI import BRepAlgoAPI_Fuse
from OCP.BRepBuilderAPI import BRepBuilderAPI_Copy
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain
from OCP.TopoDS import TopoDS_Shape
from OCP.collections import List_TopoDS_Shape

from kernel.core.errors import GeometryError
from kernel.mesh.manifold import to_manifold, union
from kernel.brep.tessellate import solid_to_mesh


def unified_faces(shape: TopoDS_Shape) -> TopoDS_Shape:
    """``shape`` with its same-domain (coplanar) faces and collinear edges merged."""
    unify = ShapeUpgrade_UnifySameDomain(shape, True, True, True)
    unify.Build()
    return unify.Shape()


def _shape_list(shapes) -> List_TopoDS_Shape:
    listed = List_TopoDS_Shape()
    for shape in shapes:
        listed.Append(shape.wrapped)
    return listed


def fuse_batched(solids: list[bd.Solid], what: str = "rib solid") -> TopoDS_Shape:
    """``solids`` fused by one parallel ``BRepAlgoAPI_Fuse`` (the first the argument, the rest tools).

    Returns the raw OCCT result; :func:`finish` trims, unifies and checks it.

    Raises
    ------
    GeometryError
        When there is nothing to fuse or OCCT fails.
    """
    if not solids:
        raise GeometryError(f"{what}: nothing to fuse (no shell and no ribs)")
    if len(solids) == 1:
        return solids[0].wrapped
    fuse = BRepAlgoAPI_Fuse()
    fuse.SetArguments(_shape_list(solids[:1]))
    fuse.SetTools(_shape_list(solids[1:]))
    fuse.SetRunParallel(True)
    try:
        fuse.Build()
    except Exception as err:  # OCP raises Standard_Failure subclasses
        raise GeometryError(f"{what}: the fuse of {len(solids)} pieces failed ({err})") from err
    if not fuse.IsDone():
        raise GeometryError(f"{what}: OCCT could not fuse the {len(solids)} pieces")
    return fuse.Shape()


def fuse_one_by_one(solids: list[bd.Solid], what: str = "rib solid") -> TopoDS_Shape:
    """The reference for :func:`fuse_batched`: ``solids`` fused one after another, as a loop would.

    Slower, since each step re-intersects the growing result (CadQuery #183);
    the tests check it gives the same solid, the benchmark times it.
    """
    if not solids:
        raise GeometryError(f"{what}: nothing to fuse (no shell and no ribs)")
    result = solids[0].wrapped
    for index, solid in enumerate(solids[1:], start=1):
        try:
            fuse = BRepAlgoAPI_Fuse(result, solid.wrapped)
        except Exception as err:  # OCP raises Standard_Failure subclasses
            raise GeometryError(f"{what}: fusing piece {index} failed ({err})") from err
        if not fuse.IsDone():
            raise GeometryError(f"{what}: OCCT could not fuse piece {index}")
        result = fuse.Shape()
    return result


def _volume(shape: TopoDS_Shape) -> float:
    """mm^3 of an OCCT shape."""
    return float(bd.Shape.cast(shape).volume)


def mesh_union_volume(solids: list[bd.Solid]) -> float:
    """mm^3: manifold3d's batched union of the solids' tessellations, an independent volume of their fuse.

    The pieces are bounded by planar polygons, so their tessellations are
    exact and the union's volume is the fuse's to rounding (measured: 3e-15
    relative on the full shelf, 7e-6 on the bowl, where manifold3d merges
    near-coincident rib corners).

    Each solid is copied first: tessellating a shape stores its triangulation
    and may widen its edges' tolerances, and OCCT's fuse of the tessellated
    shelf pieces came out invalid (``BRepCheck_Analyzer``) where the same
    pieces untouched fuse into a valid solid.
    """
    meshes = [solid_to_mesh(bd.Solid(BRepBuilderAPI_Copy(solid.wrapped).Shape())) for solid in solids]
    return float(union([to_manifold(mesh.vertices, mesh.faces, "rib piece") for mesh in meshes]).volume())


def _fused_with_slab(shell: bd.Solid | None, ribs: list[bd.Solid], what: str) -> TopoDS_Shape:
    """The ribs fused by :func:`fuse_batched`, then with the slab (when there is one) by one more fuse."""
    if not ribs:
        return shell.wrapped
    rib_union = fuse_batched(ribs, what)
    if shell is None:
        return rib_union
    try:
        fuse = BRepAlgoAPI_Fuse(shell.wrapped, rib_union)
    except Exception as err:  # OCP raises Standard_Failure subclasses
        raise GeometryError(f"{what}: fusing the ribs with the slab failed ({err})") from err
    if not fuse.IsDone():
        raise GeometryError(f"{what}: OCCT could not fuse the ribs with the slab")
    return fuse.Shape()


def fuse_checked(shell: bd.Solid | None, ribs: list[bd.Solid], tolerance: float,
                 what: str = "rib solid") -> TopoDS_Shape:
    """The ribs fused batched, then with the slab; its volume checked against :func:`mesh_union_volume`.

    When the volumes differ by more than ``tolerance`` (relative), every
    piece is fused one by one (:func:`fuse_one_by_one`) and checked the same
    way: OCCT's fuse can return a valid solid that lost a piece (see the
    module notes).

    Parameters
    ----------
    shell : build123d.Solid or None
        The slab, or None for ribs alone.
    ribs : list of build123d.Solid
    tolerance : float
        Relative volume agreement required.

    Raises
    ------
    GeometryError
        When there is nothing to fuse, OCCT fails, or neither way passes the check.
    """
    pieces = ([shell] if shell is not None else []) + list(ribs)
    if not pieces:
        raise GeometryError(f"{what}: nothing to fuse (no shell and no ribs)")
    expected = mesh_union_volume(pieces)
    fused = _fused_with_slab(shell, ribs, what)
    if abs(_volume(fused) - expected) <= tolerance * expected:
        return fused
    fused = fuse_one_by_one(pieces, what)
    if abs(_volume(fused) - expected) <= tolerance * expected:
        return fused
    raise GeometryError(f"{what}: OCCT's fuse gives {_volume(fused):.6g} mm^3 where the union of its pieces is "
                        f"{expected:.6g} mm^3; try another cell size or min_feature")


def finish(fused: TopoDS_Shape, what: str = "rib solid") -> bd.Solid:
    """The fused pieces with their same-domain faces unified, checked: one valid solid.

    Raises
    ------
    GeometryError
        When the result is invalid or not one solid.
    """
    shape = unified_faces(fused)
    if not BRepCheck_Analyzer(shape).IsValid():
        raise GeometryError(f"{what}: OCCT reports the fused solid invalid; try another min_feature or cell size")
    solids = bd.Shape.cast(shape).solids()
    if len(solids) != 1:
        raise GeometryError(f"{what}: the fuse left {len(solids)} solids, not one; some rib touches nothing else "
                            "(use a shell, or a min_feature with drop_traces off)")
    return solids[0]
