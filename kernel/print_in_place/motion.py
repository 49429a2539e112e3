"""How a joint's part B moves: the kinematic pair, its range, and the joint's frame.

:class:`Motion` and :class:`JointFrame` describe a built joint
(:class:`kernel.print_in_place.solids.JointResult`) in plain numbers: mm,
degrees and unit axes. Standard library and :mod:`kernel.core` only;
:meth:`Motion.location` imports build123d when it is called.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import TYPE_CHECKING

from kernel.core.parameters import UNIT_ANGLE, UNIT_LENGTH, check_number

if TYPE_CHECKING:
    import build123d as bd

Vector3 = tuple[float, float, float]


class MotionKind(str, Enum):
    """The kinematic pair of a joint."""

    REVOLUTE = "revolute"
    SPHERICAL = "spherical"
    PRISMATIC = "prismatic"


@dataclass(frozen=True)
class JointFrame:
    """Where the joint is: ``origin`` (mm) and unit ``axis``.

    The axis is the hinge axis, the pin axis of the ball at rest, or the
    direction of travel of the slider.
    """

    origin: Vector3
    axis: Vector3


@dataclass(frozen=True)
class Motion:
    """How part B moves relative to part A.

    Attributes
    ----------
    kind : MotionKind
        Revolute (about ``axis``), spherical (tilts about ``axis``, a line
        through the ball centre perpendicular to the pin) or prismatic
        (along ``axis``).
    lower, upper : float
        The range of the motion parameter, degrees for rotations and mm for
        translations. At either end the bodies touch; beyond it they collide.
    axis : (3,) float
        Unit axis of :meth:`JointResult.pose_b`, through the frame origin.
    """

    kind: MotionKind
    lower: float
    upper: float
    axis: Vector3

    @property
    def unit(self) -> str:
        """``"mm"`` for a prismatic motion, ``"deg"`` otherwise."""
        return UNIT_LENGTH if self.kind is MotionKind.PRISMATIC else UNIT_ANGLE

    def location(self, value: float) -> bd.Location:
        """Rigid motion of part B for the motion parameter ``value`` (any finite number).

        A build123d location, so build123d is imported here, not with the parameters."""
        import build123d as bd

        value = check_number("value", value)
        if self.kind is MotionKind.PRISMATIC:
            return bd.Location(tuple(value * component for component in self.axis))
        return bd.Location((0.0, 0.0, 0.0), self.axis, value)
