"""Attach a joint to two parts: the joined parts as parametric features (App side).

``FabJoinedPart`` holds links to a joint feature, the user's part it joins and
the other part, and the side ("A" or "B"). Its ``execute()`` asks the kernel
(:func:`kernel.print_in_place.attach.joined_part`) to fuse that joint half into the
part and carve the part clear of the other half by the clearance c (thesis
§2.7, static carve). Editing the joint or a part recomputes the joined parts.
"""

from __future__ import annotations

import FreeCAD

from kernel.joints import joined_part, place_joint
from kernel.print_in_place.attach import SIDES

from fabkernel_freecad.joint_features import kernel_joint, make_joint
from fabkernel_freecad.shape_bridge import placement_from_matrix, placement_to_location, single_solid, to_part_shape
from fabkernel_freecad.stateless import StatelessProxy


class JoinedPartFeature(StatelessProxy):
    """Proxy of FabJoinedPart."""

    error = ""
    """The kernel's message of the last failed recompute ("" after a success); not saved."""

    def __init__(self, obj):
        obj.Proxy = self
        obj.addProperty("App::PropertyLink", "Joint", "Joined part", "the joint feature whose half this part carries")
        obj.addProperty("App::PropertyLink", "Part", "Joined part", "the original part (kept, hidden)")
        obj.addProperty("App::PropertyLink", "OtherPart", "Joined part", "the part joined to this one")
        obj.addProperty("App::PropertyEnumeration", "Side", "Joined part", "which half of the joint this part carries")
        obj.Side = list(SIDES)

    def execute(self, obj):
        try:
            joint = kernel_joint(obj.Joint)
            placed = joint.build().moved(placement_to_location(obj.Joint.Placement))
            part = single_solid(obj.Part.Shape, obj.Part.Label)
            other = single_solid(obj.OtherPart.Shape, obj.OtherPart.Label)
            joined = joined_part(placed, obj.Side, part, other, joint.clearance)
        except Exception as err:
            self.error = str(err)
            FreeCAD.Console.PrintError(f"{obj.Label}: {err}\n")
            raise
        self.error = ""
        obj.Shape = to_part_shape(joined)


def make_joined_part(doc, joint_obj, part, other_part, side: str, name: str | None = None):
    """Add a FabJoinedPart for ``side`` of ``joint_obj``; the document is not recomputed."""
    obj = doc.addObject("Part::FeaturePython", name or f"{part.Name}_joined")
    JoinedPartFeature(obj)
    obj.Joint, obj.Part, obj.OtherPart, obj.Side = joint_obj, part, other_part, side
    obj.Label = f"{part.Label} ({joint_obj.Label} {side})"
    if FreeCAD.GuiUp:
        obj.ViewObject.Proxy = 0  # the default Part view provider
    return obj


def attach_joint(doc, joint_name: str, part_a, part_b, origin, axis=None, **values):
    """Place a new joint at ``origin`` (and ``axis``) between two parts and join them.

    Parameters
    ----------
    joint_name : {"hinge", "slider", "ball_socket"}
    part_a, part_b : FreeCAD objects with one solid each
    origin : FreeCAD.Vector or (3,) float, mm
        A point of the picked edge (its midpoint) or the picked vertex.
    axis : FreeCAD.Vector or (3,) float, optional
        The picked edge's direction (hinge, slider).
    **values
        Joint property values (``Radius=4``, ...).

    Returns
    -------
    (joint, joined_a, joined_b)
        The new joint feature (hidden) and the two FabJoinedPart features.
        The originals are hidden, not deleted. The document is recomputed.

    Raises
    ------
    ValueError
        The kernel could not join a part (its message); the new objects are
        removed again and the originals stay as they were.
    """
    centre = part_b.Shape.Solids[0].CenterOfMass if part_b.Shape.Solids else part_b.Shape.BoundBox.Center
    placement = place_joint(joint_name, tuple(origin), None if axis is None else tuple(axis), tuple(centre))
    joint = make_joint(doc, joint_name, **values)
    joint.Placement = placement_from_matrix(placement.matrix())
    joined_a = make_joined_part(doc, joint, part_a, part_b, "A")
    joined_b = make_joined_part(doc, joint, part_b, part_a, "B")
    doc.recompute()
    failed = [obj for obj in (joint, joined_a, joined_b) if "Invalid" in obj.State]
    if failed:
        message = "; ".join(getattr(obj.Proxy, "error", "") or f"{obj.Label} failed" for obj in failed)
        for created in (joined_b, joined_a, joint):
            doc.removeObject(created.Name)
        raise ValueError(f"attaching {joint_name} to {part_a.Label} and {part_b.Label}: {message}")
    for hidden in (joint, part_a, part_b):
        hidden.Visibility = False
    return joint, joined_a, joined_b
