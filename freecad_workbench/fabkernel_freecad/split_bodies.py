"""Split a joint feature into two plain solid objects, one per body (App side).

The copies are ``Part::Feature`` objects holding body A and body B where the
joint places them, for export or further modelling; the joint is hidden.
"""

from __future__ import annotations

BODY_NAMES = ("A", "B")


def split_bodies(doc, joint_obj) -> tuple:
    """Add ``<Label>_A`` and ``<Label>_B`` solids copied from ``joint_obj``; return them.

    Raises
    ------
    ValueError
        The joint's shape does not hold exactly two solids (recompute it first).
    """
    solids = joint_obj.Shape.Solids
    if len(solids) != len(BODY_NAMES):
        raise ValueError(f"{joint_obj.Label}: has {len(solids)} solids, expected 2; recompute it first")
    copies = []
    for body_name, solid in zip(BODY_NAMES, solids):
        copy = doc.addObject("Part::Feature", f"{joint_obj.Name}_{body_name}")
        copy.Label = f"{joint_obj.Label}_{body_name}"
        copy.Shape = solid.copy()
        copies.append(copy)
    joint_obj.Visibility = False
    return tuple(copies)
