"""Settings of a rigid mold box and of a silicone pour box: light, validated dataclasses.

:class:`MoldBox` (the two-piece rigid mold of :mod:`kernel.casting.mold.box`)
and :class:`PourBoxSettings` (the silicone pour box of
:mod:`kernel.casting.mold.pour_box`) are plain parameter objects whose
``__post_init__`` checks every field against :mod:`kernel.core.limits`. They
live apart from the builders so that the command line and the workbench can
build their forms and parsers from the fields (:func:`kernel.core.parameters.field_info`)
without importing manifold3d, scipy or trimesh: this module imports numpy,
the core and :mod:`kernel.casting.mold.keys` only.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, fields

import numpy as np

from kernel.casting.mold.keys import EMBED, RegistrationKey
from kernel.core.limits import (
    MAXIMUM_CAVITIES,
    MAXIMUM_FEATURE_COUNT,
    MAXIMUM_POLYGON_SIDES,
    MAXIMUM_WALL_MM,
    check_count,
    check_length,
)
from kernel.core.parameters import UNIT_ANGLE, UNIT_LENGTH, check_number, parameter, require

MAXIMUM_CAVITY_OFFSET_MM = 0.5
"""mm: the largest ``|cavity_offset|``. Printers print holes a few tenths of a mm
small or large; moving the surface's vertices (:func:`kernel.casting.mold.box.offset_surface`) is a true
offset only while it is small against the part's features."""


@dataclass(frozen=True)
class MoldBox:
    """Parameters of a two-piece mold box (mm, degrees, percent).

    Defaults are common practice for printed molds of resin, foam or candy.
    """

    wall: float = parameter(10.0, UNIT_LENGTH, "", "wall between the cavities and the block's outer faces")
    cavity_wall: float = parameter(6.0, UNIT_LENGTH, "", "minimum wall between two cavities")
    columns: int = parameter(1, "", "", "cavities side by side (across the pour direction)")
    rows: int = parameter(1, "", "", "cavities stacked along the pour direction, joined by runners")
    shrinkage: float = parameter(0.0, "%", "", "scale of the cavity for the material's shrinkage")
    cavity_offset: float = parameter(0.0, UNIT_LENGTH, "", "cavity surface moved out along its normals (< 0: in), "
                                     "for a printer that prints holes too small (too large); after shrinkage")
    spout_radius: float = parameter(2.5, UNIT_LENGTH, "", "pour spout radius at the cavity (runners too)")
    spout_outer_radius: float = parameter(4.0, UNIT_LENGTH, "", "pour spout radius at the outside (a funnel)")
    vents: int = parameter(4, "", "", "most vents per cast body, one at each local maximum of its parting line "
                           "other than the spout's (where air is trapped); 0: none")
    vent_radius: float = parameter(1.0, UNIT_LENGTH, "", "vent radius")
    slits: int = parameter(2, "", "", "wedge slits on the side faces at the plane")
    slit_width: float = parameter(4.0, UNIT_LENGTH, "", "wedge slit opening across the plane")
    slit_depth: float = parameter(3.0, UNIT_LENGTH, "", "wedge slit depth into the block")
    slit_length: float = parameter(12.0, UNIT_LENGTH, "", "wedge slit length along the face")
    slit_clearance: float = parameter(3.0, UNIT_LENGTH, "", "minimum distance from a wedge slit to the cavities")
    keys: int = parameter(4, "", "", "registration keys")
    key_radius: float = parameter(2.5, UNIT_LENGTH, "", "key bump radius at the plane")
    key_height: float = parameter(2.0, UNIT_LENGTH, "", "key bump height")
    key_taper: float = parameter(45.0, UNIT_ANGLE, "", "key slant faces' angle to the plane normal")
    key_clearance: float = parameter(0.3, UNIT_LENGTH, "", "gap between key bump and socket")
    key_wall: float = parameter(1.5, UNIT_LENGTH, "", "minimum wall between a key socket and the cavities or edges")
    channel_sides: int = parameter(32, "", "", "polygon sides of channels (rounded up to an even number)")
    key_sides: int = parameter(24, "", "", "polygon sides of keys")

    def __post_init__(self) -> None:
        for item in fields(self):  # store plain ints and floats (NumPy scalars count as numbers)
            value = getattr(self, item.name)
            if item.metadata["unit"] == "":
                require(isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_)), item.name, value, "must be a whole number")
                require(value >= 0, item.name, value, "must be >= 0")
                value = int(value)
            elif item.name in ("shrinkage", "cavity_offset"):
                value = check_number(item.name, value)
            else:
                value = check_length(item.name, value) if item.name != "wall" else check_length(
                    "wall", value, MAXIMUM_WALL_MM, "MAXIMUM_WALL_MM", "the thickest mold wall")
            object.__setattr__(self, item.name, value)
        require(self.columns >= 1 and self.rows >= 1, "cavities", (self.columns, self.rows), "needs at least 1 x 1")
        require(self.columns * self.rows <= MAXIMUM_CAVITIES, "cavities", f"{self.columns}x{self.rows}",
                f"columns x rows = {self.columns * self.rows:,} cavities, more than the {MAXIMUM_CAVITIES} of one mold "
                "(kernel.core.limits.MAXIMUM_CAVITIES); mold fewer at a time (e.g. 8x8)")
        for name in ("keys", "vents", "slits"):
            check_count(name, getattr(self, name), MAXIMUM_FEATURE_COUNT,
                        advice="kernel.core.limits.MAXIMUM_FEATURE_COUNT: a few of each open and register a mold")
        for name, fewest in (("channel_sides", 8), ("key_sides", 6)):
            check_count(name, getattr(self, name), MAXIMUM_POLYGON_SIDES, fewest,
                        advice=f"kernel.core.limits.MAXIMUM_POLYGON_SIDES: {MAXIMUM_POLYGON_SIDES} sides are within 0.001 mm of a 10 mm circle")
        require(-50.0 < self.shrinkage < 50.0, "shrinkage", self.shrinkage, "must be between -50 and 50 %")
        require(abs(self.cavity_offset) <= MAXIMUM_CAVITY_OFFSET_MM, "cavity_offset", self.cavity_offset,
                f"must be between -{MAXIMUM_CAVITY_OFFSET_MM:g} and {MAXIMUM_CAVITY_OFFSET_MM:g} mm "
                "(kernel.casting.mold.settings.MAXIMUM_CAVITY_OFFSET_MM: a printer's sizing error is a few tenths of a mm); "
                "scale the part for larger changes")
        require(self.spout_outer_radius >= self.spout_radius, "spout_outer_radius", self.spout_outer_radius, f"must be >= spout_radius = {self.spout_radius}")
        if self.slits:
            require(self.slit_depth + self.slit_clearance <= self.wall, "slit_depth", self.slit_depth,
                    f"plus slit_clearance ({self.slit_clearance}) must fit in the wall ({self.wall})")
        require(self.key_taper < 90.0, "key_taper", self.key_taper, "must be < 90 degrees")
        if self.keys:
            self._check_keys()

    def _check_keys(self) -> None:
        top = self.key_radius * math.cos(math.pi / self.key_sides) - self.key_height * math.tan(math.radians(self.key_taper))
        require(top > 0, "key_height", self.key_height, f"the key would end in a point below it: at most "
                f"{self.key_radius * math.cos(math.pi / self.key_sides) / math.tan(math.radians(self.key_taper)):.3g} mm for this radius and taper")
        socket = RegistrationKey(np.zeros(2), self.key_radius, self.key_height, self.key_taper, self.key_clearance, self.key_sides).socket_radius
        require(socket + self.key_wall <= self.wall, "key_radius", self.key_radius,
                f"the socket (radius {socket:.3g} with clearance {self.key_clearance}) plus key_wall ({self.key_wall}) must fit in the wall ({self.wall})")



@dataclass(frozen=True)
class PourBoxSettings:
    """Parameters of a pour box for a two-part silicone mold (mm, degrees).

    ``parting_offset`` is the plane ``up . x = offset`` in the master's own
    coordinates; ``None`` puts it through the master's widest section.
    """

    silicone_thickness: float = parameter(10.0, UNIT_LENGTH, "t", "silicone between the master's bounding box and the box's walls, floor and rim")
    wall_thickness: float = parameter(2.0, UNIT_LENGTH, "", "printed box walls and floor")
    sprue_diameter: float = parameter(6.0, UNIT_LENGTH, "", "sprue (the resin's pour hole) diameter")
    sprue_length: float = parameter(10.0, UNIT_LENGTH, "", "how far the sprue stands above the box's rim, to hold the master by")
    sprue_sides: int = parameter(32, "", "", "polygon sides of the sprue")
    parting_offset: float | None = parameter(None, UNIT_LENGTH, "", "parting plane up . x = offset, in the master's coordinates")
    keys: int = parameter(4, "", "", "registration keys at the parting plane (sockets in half 1, bumps on half 2)")
    key_radius: float = parameter(2.5, UNIT_LENGTH, "", "key radius at the parting plane")
    key_height: float = parameter(2.0, UNIT_LENGTH, "", "key depth below the parting plane")
    key_taper: float = parameter(30.0, UNIT_ANGLE, "", "key slant faces' angle to the pour direction")
    key_clearance: float = parameter(0.0, UNIT_LENGTH, "", "gap between bump and socket (0: half 2 fills the sockets)")
    key_wall: float = parameter(1.5, UNIT_LENGTH, "", "least silicone between a key and the master, the sprue or the box")
    key_sides: int = parameter(24, "", "", "polygon sides of the keys")

    def __post_init__(self) -> None:
        sides_advice = f"kernel.core.limits.MAXIMUM_POLYGON_SIDES: {MAXIMUM_POLYGON_SIDES} sides are within 0.001 mm of a 10 mm circle"
        for item in fields(self):
            value = getattr(self, item.name)
            if item.name == "keys":
                value = check_count("keys", value, MAXIMUM_FEATURE_COUNT, advice="kernel.core.limits.MAXIMUM_FEATURE_COUNT: a few keys register a mold")
            elif item.name in ("sprue_sides", "key_sides"):
                value = check_count(item.name, value, MAXIMUM_POLYGON_SIDES, 8 if item.name == "sprue_sides" else 6, advice=sides_advice)
            elif item.name in ("silicone_thickness", "wall_thickness"):
                value = check_length(item.name, value, MAXIMUM_WALL_MM, "MAXIMUM_WALL_MM", "the thickest mold wall")
            elif item.name in ("key_taper", "key_clearance"):
                value = check_number(item.name, value)
            elif item.name == "parting_offset":
                value = None if value is None else check_number(item.name, value)
            else:
                value = check_length(item.name, value)
            object.__setattr__(self, item.name, value)
        require(0.0 <= self.key_taper < 90.0, "key_taper", self.key_taper, "must be >= 0 and < 90 degrees; 30 releases silicone well")
        require(0.0 <= self.key_clearance <= self.key_height, "key_clearance", self.key_clearance,
                f"must be >= 0 and <= key_height ({self.key_height}); 0 when the second pour fills the sockets")
        if self.keys:
            self._check_keys()

    def _check_keys(self) -> None:
        apothem = self.key_radius * math.cos(math.pi / self.key_sides)
        slope = math.tan(math.radians(self.key_taper))
        require(apothem - self.key_height * slope > 0, "key_height", self.key_height,
                f"the key would end in a point: at most {apothem / slope if slope else math.inf:.3g} mm for this radius and taper")
        depth = self.key_height + self.key_clearance + self.key_wall
        require(depth <= self.silicone_thickness, "key_height", self.key_height,
                f"plus key_clearance ({self.key_clearance}) and key_wall ({self.key_wall}) must fit in the silicone_thickness "
                f"({self.silicone_thickness}) under the parting plane; lower key_height or raise silicone_thickness")

    def key(self, centre) -> RegistrationKey:
        """The key at ``centre`` (2,) mm (across, up of :func:`key_frame`)."""
        return RegistrationKey(np.asarray(centre, dtype=np.float64), self.key_radius, self.key_height, self.key_taper,
                               self.key_clearance, self.key_sides)

    @property
    def key_footprint(self) -> float:
        """mm: circumradius of a key's widest section, its socket :data:`EMBED` past the plane."""
        key = self.key(np.zeros(2))
        return (key.socket_base_apothem + EMBED * key.slope) / math.cos(math.pi / self.key_sides)

    @property
    def sprue_area(self) -> float:
        """mm^2: the sprue's cross-section, a regular ``sprue_sides``-gon of circumradius ``sprue_diameter / 2``."""
        radius = self.sprue_diameter / 2
        return 0.5 * self.sprue_sides * radius**2 * math.sin(2 * math.pi / self.sprue_sides)
