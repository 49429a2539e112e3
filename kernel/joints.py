"""Print-in-place joints (thesis 003 ch. 2): the façade of :mod:`kernel.print_in_place`.

The hinge, ball-and-socket and slider as validated parameter dataclasses
whose ``build()`` gives the two bodies as B-rep solids (a
:class:`JointResult`); placing a joint between two parts and attaching it to
them; the clearance checks; writing a joint to STEP, BREP, STL or OpenSCAD.
Scripts, the command line and the workbench import from here; the internals
never do. Importing this module loads build123d.
"""

from __future__ import annotations

from kernel.print_in_place.attach import join_parts, joined_part
from kernel.print_in_place.clearance import common_volume, interferes, minimum_distance
from kernel.print_in_place.motion import JointFrame, Motion, MotionKind
from kernel.print_in_place.output import OUTPUT_SUFFIXES, check_output_paths, joint_files, write_joint
from kernel.print_in_place.parameters import JOINT_TYPES, BallSocket, Hinge, Slider
from kernel.print_in_place.placement import JointPlacement, place_joint
from kernel.print_in_place.solids import JointResult

__all__ = [
    # the joints
    "JOINT_TYPES",
    "BallSocket",
    "Hinge",
    "JointFrame",
    "JointResult",
    "Motion",
    "MotionKind",
    "Slider",
    # placing and attaching
    "JointPlacement",
    "join_parts",
    "joined_part",
    "place_joint",
    # clearance
    "common_volume",
    "interferes",
    "minimum_distance",
    # writing
    "OUTPUT_SUFFIXES",
    "check_output_paths",
    "joint_files",
    "write_joint",
]
