"""Limits on the work one request may ask for, each with its reason (issue 19).

A parameter that would make a stage's time or memory unbounded (a part a
kilometre wide, ten thousand cavities, a million polygon sides, a cell size
far below the part) is refused before any stage starts, against one of these
constants, by a :class:`~kernel.core.parameters.ParameterError` that names the
parameter, its value, the limit and what to change. Rules that belong to one
stage (the demolding proof's step, the rib cell count, the knuckle count)
live with that stage and use these. Lengths in mm.
"""

from __future__ import annotations

import numbers

import numpy as np

from kernel.core.parameters import ParameterError, check_positive

MAXIMUM_PART_SIZE_MM = 1000.0
"""mm: the largest extent of a part (its bounding box, after ``--scale``) and the
largest length of a parametric part. A metre is past the build volume of common
printers and mills; the work at fixed millimetre spacings (mold key candidates
1 mm apart, demolding samples 0.5 mm apart, rib cells) grows with it, and
single-precision output (STL, 3MF) resolves 0.06 um at a metre but 0.06 mm at a
kilometre, where mold halves no longer survive it."""

MINIMUM_PART_SIZE_MM = 0.1
"""mm: the smallest extent of a part. Below a tenth of a millimetre no printer
resolves it, and the kernel's absolute tolerances (1e-6 mm, 1e-6 mm^3) stop
being small against it; usually a wrong ``--scale`` (a part in metres)."""

MAXIMUM_MOLD_FACES = 400_000
"""Faces of all the cavities of a mold (the cast's faces times the cavity count).
The booleans of the halves meet every one of them: a 1.31M-face sphere ran
4:47 at 7.3 GB (about 5.6 kB a face) and then failed in single precision;
400,000 faces stay under about 2.3 GB. Decimate the mesh first."""

MAXIMUM_CASTABLE_FACES = 200_000
"""Faces of a cast to deform (``castable``, ``mold --deform``). fTetWild meshes
its volume with several tetrahedra per surface face, and every elastoplastic
run solves the ARAP system on them: half the mold's limit, since the
tetrahedral mesh, not the surface, is what each run works on. Decimate first."""

MAXIMUM_DEFORM_RUNS = 2_000
"""Elastoplastic runs of one deformation (``--max-runs``; default 200). A run
is 20 local-global iterations, about 0.4 s on Spot's tetrahedra here, so this
is a quarter of an hour of runs at that size; past it a shape that has not
become castable needs pins, weights or another plane, not more runs."""

MAXIMUM_CAVITIES = 64
"""Cavities of one mold (columns x rows). Each adds a boolean of the cast's faces
to both halves, channels and wall distance queries; 8 x 8 is more than a print
bed holds of any part worth molding."""

MAXIMUM_WALL_MM = 200.0
"""mm: the thickest mold wall. Printed molds use 5-20 mm; the block's outline,
and with it the key candidates (1 mm apart) and the demolding travel, grows
with the wall (``--wall 1e9`` asked for billions of candidates)."""

MAXIMUM_POLYGON_SIDES = 256
"""Sides of the polygons that stand for circles (channels, keys). At 256 sides
a 10 mm radius is within 0.001 mm of its circle, a hundredth of a print
layer; every side is faces in every boolean (a million sides never ended)."""

MAXIMUM_FEATURE_COUNT = 64
"""Keys, vents per cavity and wedge slits of a mold: each is a solid in the
booleans and distance queries; a few of each open and register a mold."""


def check_count(name: str, value, largest: int, smallest: int = 0, advice: str = "") -> int:
    """``value`` as an int, or :class:`ParameterError` unless it is a whole number in ``smallest..largest``.

    NumPy integers count; ``bool`` and floats don't.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ParameterError(name, value, f"must be a whole number, not {type(value).__name__}")
    if not smallest <= int(value) <= largest:
        tail = f"; {advice}" if advice else ""
        raise ParameterError(name, value, f"must be a whole number in {smallest}..{largest:,}{tail}")
    return int(value)


def check_length(name: str, value, largest: float = MAXIMUM_PART_SIZE_MM, limit: str = "MAXIMUM_PART_SIZE_MM",
                 what: str = "the largest part the kernel builds") -> float:
    """``value`` (mm) as a float, or :class:`ParameterError` unless finite, > 0 and
    <= ``largest`` (the constant named ``limit``, which is ``what``)."""
    length = check_positive(name, value)
    if length > largest:
        raise ParameterError(name, value, f"must be <= {largest:g} mm (kernel.core.limits.{limit}, {what}); use a smaller {name}")
    return length


def part_size(vertices) -> float:
    """mm: the largest extent of the axis-aligned bounding box of ``vertices`` (n, 3)."""
    vertices = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    return float(np.ptp(vertices, axis=0).max()) if len(vertices) else 0.0


def check_part_size(vertices, name: str = "size", value=None, advice: str | None = None) -> float:
    """The part's size (mm), or :class:`ParameterError` naming ``name = value``
    (default: the size itself) unless it lies between :data:`MINIMUM_PART_SIZE_MM`
    and :data:`MAXIMUM_PART_SIZE_MM`; ``advice`` defaults to :func:`scale_advice`.
    The CLI names its ``scale``."""
    size = part_size(vertices)
    shown = size if value is None else value
    advice = scale_advice(size) if advice is None else advice
    if not size <= MAXIMUM_PART_SIZE_MM:
        raise ParameterError(name, shown, f"the part is {size:.4g} mm across, beyond the largest part of "
                             f"{MAXIMUM_PART_SIZE_MM:g} mm (kernel.core.limits.MAXIMUM_PART_SIZE_MM); {advice}")
    if not size >= MINIMUM_PART_SIZE_MM:
        raise ParameterError(name, shown, f"the part is {size:.4g} mm across, below the smallest part of "
                             f"{MINIMUM_PART_SIZE_MM:g} mm (kernel.core.limits.MINIMUM_PART_SIZE_MM); {advice}")
    return size


SMALL_PART_MM = 5.0
"""mm: a part whose largest extent is below this gets a warning naming ``--scale``:
few parts worth molding or printing are smaller, and a file in centimetres,
inches or metres read as mm comes out this small (a 15 cm part in metres is 0.15)."""

LARGE_PART_MM = 2000.0
"""mm: a part whose largest extent is above this gets the same warning (a file in
micrometres); parts above :data:`MAXIMUM_PART_SIZE_MM` are refused with the advice."""

USUAL_PART_RANGE_MM = (10.0, 500.0)
"""mm: the sizes of most printed or molded parts; the suggested ``--scale`` brings
the part's largest extent into this range."""

UNIT_SCALES = {"cm": 10.0, "in": 25.4, "m": 1000.0, "um": 0.001}
"""mm per unit of the usual units a mesh file is in besides mm (``--units``, :func:`likely_scales`)."""

UNIT_NAMES = {"cm": "centimetres", "in": "inches", "m": "metres", "um": "micrometres"}
"""The units of :data:`UNIT_SCALES` in words."""


def likely_scales(size: float) -> list[tuple[str, float]]:
    """(unit, factor) pairs of :data:`UNIT_SCALES` that bring a part ``size`` mm across
    into :data:`USUAL_PART_RANGE_MM`, smallest factor first; when none does, the one
    that comes nearest (by ratio)."""
    low, high = USUAL_PART_RANGE_MM
    fitting = [(unit, factor) for unit, factor in UNIT_SCALES.items() if low <= size * factor <= high]
    if fitting or not size > 0:
        return sorted(fitting, key=lambda pair: pair[1])
    distance = lambda pair: abs(np.log(size * pair[1] / np.sqrt(low * high)))  # noqa: E731
    return [min(UNIT_SCALES.items(), key=distance)]


def scale_advice(size: float) -> str:
    """Words naming ``--scale`` with the likely factors for a part ``size`` mm across."""
    options = " or ".join(f"--scale {factor:g} (a file in {UNIT_NAMES[unit]})" for unit, factor in likely_scales(size))
    return f"the mesh must be in mm: use {options or '--scale'}"


def unit_warning(size: float, file_size: float | None = None) -> str | None:
    """A warning (words) for a part ``size`` mm across, below :data:`SMALL_PART_MM` or
    above :data:`LARGE_PART_MM`, with the factors for a file whose part is ``file_size``
    across in its own units (default ``size``: no ``--scale`` given); None for a usual size."""
    if SMALL_PART_MM <= size <= LARGE_PART_MM:
        return None
    bound = f"under {SMALL_PART_MM:g} mm" if size < SMALL_PART_MM else f"over {LARGE_PART_MM:g} mm"
    return f"the part is {size:.4g} mm across, {bound}; {scale_advice(size if file_size is None else file_size)}"


def size_text(vertices) -> str:
    """The part's bounding box in words, e.g. ``"the part is 1.5 x 1.2 x 0.9 mm"``."""
    vertices = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    extent = np.ptp(vertices, axis=0) if len(vertices) else np.zeros(3)
    return "the part is " + " x ".join(f"{value:.4g}" for value in extent) + " mm"


def check_mold_faces(face_count: int, cavities: int = 1) -> None:
    """:class:`ParameterError` (named ``faces``) unless ``face_count * cavities`` <= :data:`MAXIMUM_MOLD_FACES`."""
    total = int(face_count) * int(cavities)
    if total > MAXIMUM_MOLD_FACES:
        what = f"{int(face_count):,} faces" + (f" x {int(cavities)} cavities" if cavities > 1 else "")
        raise ParameterError("faces", int(face_count), f"{what} is more than the {MAXIMUM_MOLD_FACES:,} faces a "
                             "mold's booleans take (kernel.core.limits.MAXIMUM_MOLD_FACES); decimate the mesh to at most "
                             f"{MAXIMUM_MOLD_FACES // max(int(cavities), 1):,} faces (trimesh's "
                             "simplify_quadric_decimation, Blender's Decimate) or mold fewer cavities")


def check_castable_faces(face_count: int) -> None:
    """:class:`ParameterError` (named ``faces``) unless ``face_count`` <= :data:`MAXIMUM_CASTABLE_FACES`."""
    if int(face_count) > MAXIMUM_CASTABLE_FACES:
        raise ParameterError("faces", int(face_count), f"is more than the {MAXIMUM_CASTABLE_FACES:,} faces a deformation "
                             "takes (kernel.core.limits.MAXIMUM_CASTABLE_FACES); decimate the mesh to at most "
                             f"{MAXIMUM_CASTABLE_FACES:,} faces (trimesh's simplify_quadric_decimation, Blender's Decimate)")
