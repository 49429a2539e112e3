"""Registration keys' dimensions: regular-polygon frustums on the cut plane.

A key is a bump on one half in a socket of the other whose faces are the
bump's faces moved out by the key clearance; its slant faces release along
any direction within the taper angle of the plane normal. This module holds
the dimensions and volumes only (numpy and the standard library), so the
mold settings (:mod:`kernel.casting.mold.settings`) validate with them
without loading a geometry library; the solids are
:func:`kernel.casting.mold.features.key_bump` and ``key_socket``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

EMBED = 1.0
"""mm: features reach this far past the surfaces they cut, so booleans never
meet coplanar faces (a spout pokes out of the top face, a bump sinks into
its half)."""


def frustum_volume(sides: int, base_apothem: float, top_apothem: float, height: float) -> float:
    """mm^3 of a regular ``sides``-gon frustum with these apothems (mm) and height (mm)."""
    return sides * math.tan(math.pi / sides) * height * (base_apothem**2 + base_apothem * top_apothem + top_apothem**2) / 3.0


@dataclass(frozen=True)
class RegistrationKey:
    """A frustum bump on half 2 at ``centre`` (on the plane) and its socket in half 1.

    Attributes
    ----------
    centre : (2,) float, mm
        (across, up) on the plane.
    radius : float, mm
        Circumradius of the bump's base polygon.
    height : float, mm
        Bump height above the plane.
    taper : float, degrees
        Angle of the slant faces to the plane normal.
    clearance : float, mm
        Distance between every bump face and its socket face.
    sides : int
        Sides of the polygon.
    """

    centre: np.ndarray
    radius: float
    height: float
    taper: float
    clearance: float
    sides: int

    @property
    def base_apothem(self) -> float:
        return self.radius * math.cos(math.pi / self.sides)

    @property
    def slope(self) -> float:
        """Apothem lost per mm of height."""
        return math.tan(math.radians(self.taper))

    @property
    def socket_base_apothem(self) -> float:
        """The bump's slant faces moved out by the clearance: + clearance / cos(taper)."""
        return self.base_apothem + self.clearance / math.cos(math.radians(self.taper))

    @property
    def socket_radius(self) -> float:
        """Circumradius (mm) of the socket's opening on the plane."""
        return self.socket_base_apothem / math.cos(math.pi / self.sides)

    @property
    def bump_volume(self) -> float:
        """mm^3 of the bump above the plane."""
        return frustum_volume(self.sides, self.base_apothem, self.base_apothem - self.height * self.slope, self.height)

    @property
    def socket_volume(self) -> float:
        """mm^3 of the socket (above the plane)."""
        height = self.height + self.clearance
        return frustum_volume(self.sides, self.socket_base_apothem, self.socket_base_apothem - height * self.slope, height)
