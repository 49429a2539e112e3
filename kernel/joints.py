"""Print-in-place joints (thesis 003 ch. 2): the façade of :mod:`kernel.print_in_place`.

The hinge, ball-and-socket and slider as validated parameter dataclasses whose
``build()`` gives the two bodies as B-rep solids; placing a joint between two
parts and attaching it to them; the clearance checks; writing a joint to
STEP/BREP/STL/3MF. Scripts, the command line and the workbench import from
here; the internals never do.
"""

from __future__ import annotations

from kernel.print_in_place.attach import join_parts, joined_part
from kernel.print_in_place.clearance import common_volume, interferes, minimum_distance
from kernel.print_in_place.joint_solids import (
    JOINT_TYPES,
    BallSocket,
    Hinge,
    JointFrame,
    JointResult,
    Motion,
    MotionKind,
    Slider,
)
from kernel.print_in_place.output import joint_files, write_joint
from kernel.print_in_place.placement import JointPlacement, place_joint

__all__ = [
    "JOINT_TYPES",
    "BallSocket",
    "Hinge",
    "JointFrame",
    "JointPlacement",
    "JointResult",
    "Motion",
    "MotionKind",
    "Slider",
    "common_volume",
    "interferes",
    "join_parts",
    "joined_part",
    "joint_files",
    "minimum_distance",
    "place_joint",
    "write_joint",
]
