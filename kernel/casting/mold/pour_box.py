"""Pour boxes for two-part silicone molds: a master on a sprue in a box, and the silicone it takes.

The mold maker's way (issue 20, item 9): the master hangs on a sprue, a rod
from its top out past the box's rim that becomes the resin's pour hole; the
box's walls, floor and rim stand ``silicone_thickness`` from the master's
bounding box; the first half is poured up to a parting plane across the pour
direction, keyed there, and the second half on top. Everything is built in
the *pour pose*: ``up`` turned to +z, the box centred on the z axis with its
floor on z = 0 (:func:`pour_pose`). The keys are :class:`RegistrationKey`
frustums in a frame whose normal points down: sockets sink into half 1
(lower), and half 2 (upper) fills them as bumps. The halves part along
up; the master comes out of the silicone by flexing it, which no
translation test proves: the report says whether it would come out rigidly.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import manifold3d
import numpy as np

from kernel.casting.mold.features import key_bump, key_socket
from kernel.casting.mold.frame import MoldFrame, mold_frame
from kernel.casting.mold.keys import EMBED, RegistrationKey
from kernel.casting.mold.settings import PourBoxSettings
from kernel.core.errors import GeometryError
from kernel.core.limits import check_mold_faces, check_part_size
from kernel.core.parameters import ParameterError, unit_vector
from kernel.core.progress import Progress
from kernel.core.tolerances import TOLERANCES
from kernel.mesh.manifold import checked, to_manifold, union

PARTING_LEVELS = 63
"""Heights at which the master's sections are compared to find its widest one (the
default parting plane): odd, so that a prism's tie of equal sections resolves to
its middle level, and enough to place the plane within 1/63 of the master's height."""

PARTING_TIE = 1e-6
"""Sections whose areas are within this share of the largest tie for the widest one."""

KEY_CANDIDATE_SPACING_MM = 1.0
"""mm: spacing of the key candidates around the box, as the rigid mold's 1 mm."""

TOP_BAND = 1e-6
"""Share of the master's height: vertices this close to its top count as the top
(a flat top's centre, not one of its corners, carries the sprue)."""


@dataclass(frozen=True)
class PourBox:
    """A built pour box, all in the pour pose (mm; up = +z, the box's floor on z = 0).

    Attributes
    ----------
    settings : PourBoxSettings
    pose : (4, 4) float
        From the master's coordinates to the pour pose.
    inner_low, inner_high : (3,) float, mm
        Corners of the box's inside, which the silicone fills up to the rim.
    parting_height : float, mm
        z of the parting plane.
    master, sprue : manifold3d.Manifold
    box, silicone, half_1, half_2 : manifold3d.Manifold
        The printed open-top box; the silicone = inside minus master and sprue;
        its part below the plane less the sockets (half 1) and above it with
        the bumps (half 2).
    keys : tuple of RegistrationKey
        Centres in :attr:`key_frame` coordinates.
    key_frame : MoldFrame
        The parting plane's frame, normal down (-z).
    sprue_bottom, sprue_top : (3,) float, mm
        Ends of the sprue's axis: sunk in the master, and above the rim.
    parting_chosen : str
        ``"given"`` or ``"widest section"``.
    """

    settings: PourBoxSettings
    pose: np.ndarray
    inner_low: np.ndarray
    inner_high: np.ndarray
    parting_height: float
    master: manifold3d.Manifold
    sprue: manifold3d.Manifold
    box: manifold3d.Manifold
    silicone: manifold3d.Manifold
    half_1: manifold3d.Manifold
    half_2: manifold3d.Manifold
    keys: tuple
    key_frame: MoldFrame
    sprue_bottom: np.ndarray
    sprue_top: np.ndarray
    parting_chosen: str

    @property
    def inner_size(self) -> np.ndarray:
        """(3,) mm: the box's inside, x, y and z (the silicone's outline)."""
        return self.inner_high - self.inner_low

    @cached_property
    def master_on_sprue(self) -> manifold3d.Manifold:
        """The master with its sprue, one solid."""
        return union([self.master, self.sprue])

    def rings(self) -> tuple[manifold3d.Manifold, manifold3d.Manifold]:
        """The box in two rings split at the parting plane: the floor with the walls up to
        the plane (poured first), and the walls above it, stacked on it for the second pour."""
        height = self.parting_height
        return (checked(self.box.trim_by_plane((0.0, 0.0, -1.0), -height), "the box's lower ring"),
                checked(self.box.trim_by_plane((0.0, 0.0, 1.0), height), "the box's upper ring"))


def pose_rotation(up) -> np.ndarray:
    """(3, 3) rotation taking ``up`` to +z; its first row is the world axis least along
    ``up``, made orthogonal to it (the identity for up = +z)."""
    up = unit_vector(up, "up")
    axis = np.eye(3)[int(np.argmin(np.abs(up)))]
    first = axis - up * (axis @ up)
    first /= np.linalg.norm(first)
    return np.array([first, np.cross(up, first), up])


def pour_pose(vertices: np.ndarray, up, settings: PourBoxSettings) -> np.ndarray:
    """(4, 4) map from the master's coordinates to the pour pose: ``up`` to +z, the
    master's bounding box centred on the z axis with the box's floor on z = 0."""
    rotation = pose_rotation(up)
    turned = np.asarray(vertices, dtype=np.float64) @ rotation.T
    low, high = turned.min(axis=0), turned.max(axis=0)
    floor = low[2] - settings.silicone_thickness - settings.wall_thickness
    transform = np.eye(4)
    transform[:3, :3] = rotation
    transform[:3, 3] = -np.array([(low[0] + high[0]) / 2, (low[1] + high[1]) / 2, floor])
    return transform


def widest_section_height(master: manifold3d.Manifold) -> float:
    """z (mm) of the largest of :data:`PARTING_LEVELS` sections of ``master`` evenly
    inside its height; of sections tied within :data:`PARTING_TIE`, the middle one."""
    box = master.bounding_box()
    heights = box[2] + (np.arange(PARTING_LEVELS) + 0.5) / PARTING_LEVELS * (box[5] - box[2])
    areas = np.array([master.slice(float(height)).area() for height in heights])
    tied = np.flatnonzero(areas >= areas.max() * (1.0 - PARTING_TIE))
    return float(heights[tied[len(tied) // 2]])


def _sprue_axis(master: manifold3d.Manifold, vertices: np.ndarray, sprue_at, given, size: str) -> tuple[np.ndarray, float, float]:
    """(x, y) of the sprue's axis, and the heights (mm) where the vertical line there
    enters the master from above and leaves it again. The axis is above ``sprue_at``
    (pour pose; ``given`` in the master's coordinates, for the message), or at the middle
    of the master's top vertices."""
    box = master.bounding_box()
    if sprue_at is None:
        top = vertices[vertices[:, 2] >= box[5] - TOP_BAND * (box[5] - box[2])]
        axis = top[:, :2].mean(axis=0)
        if not _line_hits(master, axis, box):
            axis = vertices[int(np.argmax(vertices[:, 2])), :2]
    else:
        axis = np.asarray(sprue_at, dtype=np.float64)[:2]
    hits = _line_hits(master, axis, box)
    if len(hits) < 2:
        where = "above the sprue point" if sprue_at is not None else "through the master's top"
        raise ParameterError("sprue_at", None if given is None else np.round(given, 4).tolist(),
                             f"the vertical line {where} misses the master; the part is {size} mm: give a point over its top")
    return axis, hits[0], hits[1]


def _line_hits(master: manifold3d.Manifold, axis: np.ndarray, box) -> list[float]:
    """Heights (mm), from the top down, where the vertical line at ``axis`` (2,) crosses the master."""
    above, below = box[5] + 1.0, box[2] - 1.0
    hits = master.ray_cast((float(axis[0]), float(axis[1]), above), (float(axis[0]), float(axis[1]), below))
    heights: list[float] = []
    for height in (float(hit.position[2]) for hit in hits):  # a line through a vertex or edge hits each face there
        if not heights or heights[-1] - height > TOLERANCES.distance:
            heights.append(height)
    return heights


def sprue_solid(axis: np.ndarray, entry: float, exit_height: float, rim: float,
                settings: PourBoxSettings) -> tuple[manifold3d.Manifold, np.ndarray, np.ndarray]:
    """The sprue: a ``sprue_sides``-gon prism up the axis from inside the master (sunk by
    its radius, at most half the master's thickness there) to ``sprue_length`` above
    the ``rim``; and its axis' bottom and top (3,) mm."""
    radius = settings.sprue_diameter / 2
    bottom = entry - min(radius, 0.5 * (entry - exit_height))
    top = rim + settings.sprue_length
    prism = manifold3d.Manifold.cylinder(top - bottom, radius, radius, settings.sprue_sides)
    solid = prism.translate((float(axis[0]), float(axis[1]), bottom))
    return checked(solid, "the sprue"), np.array([axis[0], axis[1], bottom]), np.array([axis[0], axis[1], top])


def _cube(low, high) -> manifold3d.Manifold:
    return manifold3d.Manifold.cube(tuple(float(value) for value in np.subtract(high, low))).translate(tuple(float(value) for value in low))


def open_box(inner_low: np.ndarray, inner_high: np.ndarray, wall: float) -> manifold3d.Manifold:
    """The printed box: walls and floor ``wall`` mm thick around the inside, open at the rim (z = inner_high[2])."""
    outer_low = inner_low - (wall, wall, wall)
    outer_high = np.array([inner_high[0] + wall, inner_high[1] + wall, inner_high[2]])
    hollow = _cube(inner_low, inner_high + (0.0, 0.0, EMBED))
    return checked(_cube(outer_low, outer_high) - hollow, "the pour box")


def key_frame(vertices: np.ndarray, height: float) -> MoldFrame:
    """The parting plane's frame in the pour pose: normal -z, so that keys stand into half 1."""
    return mold_frame(vertices, (0.0, 0.0, -1.0), -height, up=(1.0, 0.0, 0.0))


def _key_candidates(inner_low: np.ndarray, inner_high: np.ndarray, inset: float) -> np.ndarray:
    """Points (k, 2), x and y, :data:`KEY_CANDIDATE_SPACING_MM` apart on the rectangle ``inset`` inside the box's inside."""
    x0, y0 = inner_low[:2] + inset
    x1, y1 = inner_high[:2] - inset
    if x1 <= x0 or y1 <= y0:
        return np.zeros((0, 2))
    corners = np.array([(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)])
    points = []
    for start, end in zip(corners[:-1], corners[1:]):
        count = max(int(np.ceil(np.linalg.norm(end - start) / KEY_CANDIDATE_SPACING_MM)), 1)
        points.append(start + np.outer(np.arange(count) / count, end - start))
    return np.concatenate(points)


def key_centres(obstacle: manifold3d.Manifold, inner_low: np.ndarray, inner_high: np.ndarray, height: float,
                settings: PourBoxSettings, size: str) -> np.ndarray:
    """(keys, 2) x and y of the keys: around the box, ``key_wall`` from its walls and from the
    shadow of ``obstacle`` (master and sprue) over the keys' depth, spread as far apart as they go.

    Raises
    ------
    ParameterError
        Fewer keys fit than ``settings.keys``; ``size`` is the part's size, for the message.
    """
    reach = settings.key_footprint + settings.key_wall
    depth = settings.key_height + settings.key_clearance + settings.key_wall
    slab = obstacle ^ _cube((inner_low[0] - 1, inner_low[1] - 1, height - depth),
                            (inner_high[0] + 1, inner_high[1] + 1, height + EMBED + settings.key_wall))
    candidates = _key_candidates(inner_low, inner_high, reach)
    if len(candidates) and not slab.is_empty():
        keep_out = slab.project().offset(reach, manifold3d.JoinType.Round)
        candidates = candidates[np.asarray(keep_out.winding_number(candidates)) == 0]
    chosen: list[np.ndarray] = []
    if len(candidates):
        nearest = np.full(len(candidates), np.inf)
        pick = int(np.argmax(np.linalg.norm(candidates - 0.5 * (inner_low[:2] + inner_high[:2]), axis=1)))
        while len(chosen) < settings.keys and nearest[pick] >= 2 * settings.key_footprint + settings.key_wall:
            chosen.append(candidates[pick])
            nearest = np.minimum(nearest, np.linalg.norm(candidates - candidates[pick], axis=1))
            pick = int(np.argmax(nearest))
    if len(chosen) < settings.keys:
        raise ParameterError("keys", settings.keys, f"only {len(chosen)} keys of radius {settings.key_radius} mm fit "
                             f"{settings.key_wall} mm (key_wall) from the master and the box walls at the parting plane; "
                             f"the part is {size} mm, with silicone_thickness {settings.silicone_thickness} mm; "
                             "raise silicone_thickness, or lower keys or key_radius")
    return np.array(chosen).reshape(-1, 2)


def _parting_height(master: manifold3d.Manifold, pose: np.ndarray, up: np.ndarray, settings: PourBoxSettings, size: str) -> tuple[float, str]:
    """z (pour pose) of the parting plane, and how it was chosen; ParameterError unless it crosses the master."""
    box = master.bounding_box()
    if settings.parting_offset is None:
        return widest_section_height(master), "widest section"
    height = settings.parting_offset + float(pose[2, 3])  # up . x = offset becomes z = offset + shift
    if not box[2] < height < box[5]:
        span = (box[2] - pose[2, 3], box[5] - pose[2, 3])
        raise ParameterError("parting_offset", settings.parting_offset,
                             f"must lie strictly between {span[0]:.4g} and {span[1]:.4g} mm, where the plane up . x = offset "
                             f"(up = {np.round(up, 6).tolist()}) crosses the master; the part is {size} mm")
    return height, "given"


def to_master(pose: np.ndarray, points) -> np.ndarray:
    """Pour-pose points, (3,) or (k, 3) mm, in the master's coordinates (``pose`` from :func:`pour_pose`)."""
    return (np.asarray(points, dtype=np.float64) - pose[:3, 3]) @ pose[:3, :3]


def _master_solid(vertices: np.ndarray, faces: np.ndarray) -> manifold3d.Manifold:
    """The master as a solid; GeometryError unless manifold3d takes it (manifold3d 4 raises on construction)."""
    try:
        return to_manifold(vertices, faces, "the master")
    except manifold3d.ManifoldError as err:
        raise GeometryError(f"the master: manifold3d refuses it ({err}); it must be a closed, outward mesh without "
                            "crossing faces: repair it first (the command's --repair)") from err


def _size_text(vertices: np.ndarray) -> str:
    return " x ".join(f"{extent:.4g}" for extent in np.ptp(vertices, axis=0))


def _silicone_halves(silicone, height: float, keys: list[RegistrationKey], frame: MoldFrame, inner):
    """Half 1 (below the plane, less the sockets) and half 2 (above it, with the bumps), checked."""
    lower = silicone.trim_by_plane((0.0, 0.0, -1.0), -height)
    upper = silicone.trim_by_plane((0.0, 0.0, 1.0), height)
    half_1 = lower - union([key_socket(key, frame) for key in keys]) if keys else lower
    half_2 = union([upper, *(key_bump(key, frame) for key in keys)]) ^ inner if keys else upper
    return checked(half_1, "silicone half 1"), checked(half_2, "silicone half 2")


def pour_box(vertices: np.ndarray, faces: np.ndarray, settings: PourBoxSettings | None = None, up=(0.0, 0.0, 1.0),
             sprue_at=None, progress: Progress | None = None) -> PourBox:
    """The pour box, master on its sprue and keyed silicone halves for a closed master.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int, outward
    settings : PourBoxSettings, default PourBoxSettings()
    up : (3,) float
        The pour direction (the silicone's surface faces it).
    sprue_at : (3,) float, mm, optional
        A point (master's coordinates) the sprue's axis passes over; default: the master's top.
    progress : callable(done, total, message), optional

    Raises
    ------
    ParameterError
        A part too small, too large or of too many faces, a parting offset off the master,
        a sprue point off it, keys that don't fit.
    GeometryError
        A master that is not a closed manifold, or a boolean that fails.
    """
    settings = PourBoxSettings() if settings is None else settings
    report = progress or (lambda done, total, message: None)
    up = unit_vector(up, "up")
    vertices = np.asarray(vertices, dtype=np.float64)
    check_part_size(vertices)
    check_mold_faces(len(faces))
    size = _size_text(vertices)
    report(0, 5, "placing the master")
    pose = pour_pose(vertices, up, settings)
    posed = vertices @ pose[:3, :3].T + pose[:3, 3]
    master = _master_solid(posed, faces)
    thickness = settings.silicone_thickness
    inner_low = posed.min(axis=0) - thickness
    inner_high = posed.max(axis=0) + thickness
    height, chosen = _parting_height(master, pose, up, settings, size)
    report(1, 5, "sprue")
    local_sprue_at = None if sprue_at is None else np.asarray(sprue_at, dtype=np.float64) @ pose[:3, :3].T + pose[:3, 3]
    axis, entry, exit_height = _sprue_axis(master, posed, local_sprue_at, sprue_at, size)
    sprue, bottom, top = sprue_solid(axis, entry, exit_height, inner_high[2], settings)
    held = checked(union([master, sprue]), "the master on its sprue")
    report(2, 5, "silicone")
    inner = _cube(inner_low, inner_high)
    silicone = checked(inner - held, "the silicone")
    report(3, 5, "keys")
    frame = key_frame(posed, height)
    centres = key_centres(held, inner_low, inner_high, height, settings, size) if settings.keys else np.zeros((0, 2))
    points = np.column_stack([centres, np.full(len(centres), height)])
    keys = [settings.key(local[:2]) for local in frame.to_local(points)]
    report(4, 5, "silicone halves")
    half_1, half_2 = _silicone_halves(silicone, height, keys, frame, inner)
    box = open_box(inner_low, inner_high, settings.wall_thickness)
    report(5, 5, "done")
    return PourBox(settings, pose, inner_low, inner_high, height, master, sprue, box, silicone, half_1, half_2,
                   tuple(keys), frame, bottom, top, chosen)


SEPARATION_STEP_SHARE = 0.5
"""The separation check's step is at most this share of the thinnest feature a
path must not step over (key height, sprue diameter, silicone thickness): two
solids that cross share volume over a travel at least the thinner one's thickness."""

SEPARATION_SAMPLES = (16, 10_000)
"""Fewest and most samples of one separation path (its travel over the step): a
long travel is cut finer than the features ask, a tiny feature on a huge box coarser."""


def separation_traces(box: PourBox) -> dict:
    """The separation check by translation (:func:`kernel.casting.mold.demolding.demolding_trace`), in the pour pose.

    ``half_2_up_off_half_1`` and ``half_1_down_off_half_2`` must be clear: the
    halves part along up with their keys. ``half_1_down_off_master`` and
    ``half_2_up_off_master`` say whether the master (on its sprue) comes out
    without flexing the silicone; where they are not clear the silicone must
    flex, which a translation test can't judge. Returns name -> DemoldingTrace.
    """
    from kernel.casting.mold.demolding import demolding_trace

    settings = box.settings
    thinnest = min(settings.sprue_diameter, settings.silicone_thickness, *([settings.key_height] if box.keys else []))
    held = box.master_on_sprue
    paths = {"half_2_up_off_half_1": (box.half_2, box.half_1, 1.0), "half_1_down_off_half_2": (box.half_1, box.half_2, -1.0),
             "half_1_down_off_master": (box.half_1, held, -1.0), "half_2_up_off_master": (box.half_2, held, 1.0)}
    traces = {}
    for name, (moving, fixed, side) in paths.items():
        travel = _diagonal(moving) + _diagonal(fixed)
        fewest, most = SEPARATION_SAMPLES
        step = min(max(SEPARATION_STEP_SHARE * thinnest, travel / most), travel / fewest)
        traces[name] = demolding_trace(moving, fixed, (0.0, 0.0, side), step)
    return traces


def _diagonal(solid: manifold3d.Manifold) -> float:
    bounds = solid.bounding_box()
    return float(np.linalg.norm(np.subtract(bounds[3:], bounds[:3])))
