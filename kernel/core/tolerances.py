"""The one set of geometric tolerances of the kernel, each with its rationale.

Every comparison of lengths, volumes or angles against zero in the kernel and
its tests goes through :data:`TOLERANCES`, so a change of policy is one edit.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Tolerances:
    """Geometric tolerances, in millimetres, cubic millimetres and radians.

    Attributes
    ----------
    distance : float, mm
        Two lengths closer than this are equal. OCCT's own confusion
        tolerance is 1e-7 mm; distance queries between B-rep solids are
        accurate to about that, so 1e-6 mm leaves a margin of ten.
    interference_volume : float, mm^3
        Two solids interfere when their common volume exceeds this. Booleans
        of solids that merely touch leave slivers of about 1e-9 mm^3; the
        smallest real overlap a joint test provokes (a 2 degree overrun of a
        hinge notch on a 2 mm barrel) is about 1e-2 mm^3.
    stl_linear_deflection : float, mm
        Largest distance between an exported STL triangle and the exact
        surface. 0.01 mm is a tenth of a typical FDM layer and keeps a
        hinge STL volume within 0.1 % of the B-rep.
    stl_angular_deflection : float, radians
        Largest angle between adjacent STL facets along a curved edge.
    removability : float
        Slack of the removability condition N.d >= tau (a cosine): a face
        counts as violating only below tau - removability. Unit vectors out of
        the L-BFGS searches carry ~1e-11 of noise (a box's optimal direction
        comes back as (4e-14, -1, 1e-11)); 1e-9 is a hundred times that.
    """

    distance: float = 1e-6
    interference_volume: float = 1e-6
    stl_linear_deflection: float = 0.01
    stl_angular_deflection: float = 0.1
    removability: float = 1e-9


TOLERANCES = Tolerances()
