"""Joining two parts with a joint: fuse each joint half into its part and carve
each part clear of the other half (thesis 003_f7a2dd4ed5d9d5f1, §2.7, the
static carve; carving the swept volume of the motion is a later step).

Part A keeps its material where the two parts meet; part B gives way, so the
joined parts end up at least the clearance c apart everywhere.
"""

from __future__ import annotations

import build123d as bd

from kernel.brep.booleans import cut_to_pieces, fuse_solids, offset_solid
from kernel.core.errors import GeometryError
from kernel.core.tolerances import TOLERANCES
from kernel.print_in_place.clearance import minimum_distance
from kernel.print_in_place.solids import JointResult

SIDES = ("A", "B")


def joined_part(joint: JointResult, side: str, part: bd.Solid, other_part: bd.Solid, clearance: float) -> bd.Solid:
    """Part ``side`` of ``joint`` joined to the user's ``part``.

    Parameters
    ----------
    joint : JointResult
        The joint, placed where it joins the parts.
    side : {"A", "B"}
        Which half of the joint goes into ``part``.
    part, other_part : build123d.Solid
        The user's two parts, in the joint's coordinates (mm).
    clearance : float, mm
        The joint's clearance c.

    Returns
    -------
    build123d.Solid
        ``part`` minus everything within c of the other joint half (and, for
        side B, within c of ``other_part``), fused with the joint half.

    Raises
    ------
    ValueError
        ``side`` is not "A" or "B".
    GeometryError
        The joint half does not touch its part, or OCCT fails.
    """
    if side not in SIDES:
        raise ValueError(f"side = {side!r}: must be 'A' or 'B'")
    own, keep_out = (joint.part_a, joint.keep_out_b) if side == "A" else (joint.part_b, joint.keep_out_a)
    tools = list(keep_out)
    if side == "B" and minimum_distance(part, other_part) < clearance - TOLERANCES.distance:
        tools.append(offset_solid(other_part, clearance, "part A (to keep part B c away from it)"))
    pieces = cut_to_pieces(part, tools, f"part {side} carved for the joint")
    try:
        return fuse_solids([*pieces, own], f"part {side} joined to joint half {side}")
    except GeometryError as err:
        raise GeometryError(f"{err}; place the joint where its half {side} reaches into part {side}") from err


def join_parts(joint: JointResult, part_a: bd.Solid, part_b: bd.Solid, clearance: float) -> tuple[bd.Solid, bd.Solid]:
    """Both joined parts, ``(joined_a, joined_b)``; see :func:`joined_part`."""
    return (
        joined_part(joint, "A", part_a, part_b, clearance),
        joined_part(joint, "B", part_b, part_a, clearance),
    )
