"""The pictures of ``analyze``, ``castable`` and ``mold``, upright with the pour direction up.

Every part is drawn as its mold would stand while it is filled: the image's
up is the pour direction, the mold frame's ``up`` (:func:`kernel.casting.mold.frame.mold_frame`;
for an analysis or a deformation, the frame ``mold`` builds by default for
that plane, so the pictures of one part agree), and the camera looks along a
horizontal axis of that frame: ``across`` (in the cut plane, whose trace is
then a line) for a cast, ``normal`` (onto the parting face) for a mold half.
Each ``*_figure`` returns a matplotlib Figure (legend of classes, colour bar
with units, scale bar in mm); :func:`kernel.pictures.legends.save_png` writes it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import trimesh

from kernel.casting.analysis.castability import CastState
from kernel.casting.analysis.report import SIDE_COLOURS, VIOLATION_COLOUR, removability_colours
from kernel.casting.mold.frame import MoldFrame, mold_frame
from kernel.core.tolerances import TOLERANCES
from kernel.mesh.manifold import to_arrays
from kernel.pictures.legends import PANEL_MARGIN, ColourBar, Note, Panel, Swatch, Trace, colour_map_colours, compose
from kernel.pictures.render import fit_view, render_view

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from kernel.casting.mold.box import Mold

PANEL_SIZE = (600, 500)
"""Width and height of each render, pixels."""
PLANE_COLOUR = (0.1, 0.1, 0.1)
CASTABLE_COLOUR = (0.15, 0.7, 0.2)
NOT_CASTABLE_COLOUR = (0.85, 0.15, 0.1)
DIRECTION_COLOURS = {1: (0.1, 0.25, 0.85), 2: (0.6, 0.2, 0.75)}
"""Gauss-sphere markers of the chosen removal directions d1 and d2."""
SPHERE_COLOUR = (0.85, 0.85, 0.85)
DISPLACEMENT_COLOUR_MAP = "YlOrRd"
"""Pale where the deformation moved nothing, dark red where it moved the most (perceptually ordered)."""
DISPLACEMENT_FLOOR_MM = 1e-3
"""Top of the displacement colour bar when nothing moved further: a micron, below any printer's resolution."""
MOLD_COLOURS = {"outer": (0.85, 0.78, 0.68), "parting": (0.55, 0.75, 0.95), "cavity": (0.95, 0.6, 0.25),
                "socket": (0.55, 0.3, 0.7), "bump": (0.2, 0.65, 0.55), "slit": (0.85, 0.4, 0.6)}
"""Mold faces: the block's outside, the parting face, cavity and channels, key sockets (half 1),
key bumps (half 2), wedge slits."""
MOLD_LABELS = {"outer": "outer faces", "parting": "parting face", "cavity": "cavity and channels",
               "socket": "key sockets (in half_1)", "bump": "key bumps (on half_2)", "slit": "wedge slits (pry here)"}
MOLD_VIEW_TILT_DEGREES = 20.0
"""Turn of the camera about the pour direction, away from square to the parting face, so that the
block's side and the depth of the cavity and the keys show."""


def cast_frame(state: CastState) -> MoldFrame:
    """The frame ``mold`` builds by default for the state's plane: its ``up`` is the pour direction."""
    return mold_frame(state.vertices, state.plane_normal, state.plane_offset)


def cast_panels(state: CastState, face_colours: np.ndarray) -> list[Panel]:
    """The cast seen along the plane from both sides (along the frame's +across, then -across),
    pour direction up, with the plane's trace and each side named at its top."""
    frame = cast_frame(state)
    local = frame.to_local(state.vertices)
    low, high = local.min(axis=0), local.max(axis=0)
    trace = Trace(frame.to_world(np.array([[0.0, low[1], 0.0], [0.0, high[1], 0.0]])), PLANE_COLOUR)
    sides = ((max(high[2], 0.0), "side 1\n(half_1, d1)"), (min(low[2], 0.0), "side 2\n(half_2, d2)"))
    labels = tuple(Note(frame.to_world(np.array([[0.0, high[1], height / 2]]))[0], text) for height, text in sides if height != 0.0)
    panels = []
    for sign, title in ((1.0, "seen along the plane, side 1 on the right"), (-1.0, "from the other side, side 1 on the left")):
        view = fit_view(state.vertices, sign * frame.across, *PANEL_SIZE, up=frame.up, margin=PANEL_MARGIN)
        image = render_view(state.vertices, state.faces, face_colours, view)
        panels.append(Panel(image, view, f"{title}\n(pour direction up)", (trace,), labels, "pour"))
    return panels


def part_size(vertices: np.ndarray) -> str:
    """The bounding box of ``vertices`` (n, 3) mm as "a x b x c mm"."""
    extent = np.ptp(np.asarray(vertices, dtype=np.float64), axis=0)
    return " x ".join(f"{value:.3g}" for value in extent) + " mm"


def removability_swatches() -> list[Swatch]:
    """The classes of :func:`kernel.casting.analysis.report.removability_colours`, and the plane's trace."""
    return [Swatch("side 1 (half_1): removable along d1", SIDE_COLOURS[1]),
            Swatch("side 2 (half_2): removable along d2", SIDE_COLOURS[2]),
            Swatch("cut by the plane, removable", SIDE_COLOURS[0]),
            Swatch("violating: not removable", VIOLATION_COLOUR),
            Swatch("parting plane", PLANE_COLOUR, line=True)]


def removability_figure(state: CastState) -> Figure:
    """Removability of every face (:func:`~kernel.casting.analysis.report.removability_colours`) from both sides of the plane."""
    normal = ", ".join(f"{value:.3g}" for value in state.plane_normal)
    title = f"Removability: plane normal ({normal}), offset {state.plane_offset:.4g} mm; part {part_size(state.vertices)}"
    return compose(cast_panels(state, removability_colours(state)), removability_swatches(), title)


def displacement_face_colours(displacement: np.ndarray, faces: np.ndarray, top: float) -> np.ndarray:
    """(m, 3) colours of the faces (m, 3) from per-vertex displacements (n,) mm, on the colour bar 0..``top`` mm."""
    return colour_map_colours(DISPLACEMENT_COLOUR_MAP, np.asarray(displacement, dtype=np.float64)[faces].mean(axis=1), 0.0, top)


def displacement_top(displacement: np.ndarray) -> float:
    """Top of the displacement colour bar, mm: the largest displacement, at least :data:`DISPLACEMENT_FLOOR_MM`."""
    return max(float(np.max(displacement, initial=0.0)), DISPLACEMENT_FLOOR_MM)


def displacement_figure(state: CastState, displacement: np.ndarray) -> Figure:
    """The deformed cast (the state's mesh) coloured by how far each vertex moved, ``displacement`` (n,) mm."""
    top = displacement_top(displacement)
    colours = displacement_face_colours(displacement, state.faces, top)
    title = f"Displacement from the input: largest {float(np.max(displacement, initial=0.0)):.3g} mm; part {part_size(state.vertices)}"
    return compose(cast_panels(state, colours), [Swatch("parting plane", PLANE_COLOUR, line=True)], title,
                   ColourBar(DISPLACEMENT_COLOUR_MAP, 0.0, top, "displacement (mm)"))


def gauss_sphere_scene(directions: np.ndarray, castable: np.ndarray, direction_1=None, direction_2=None):
    """Unit sphere with a marker at both ends of each direction (k, 3) (castable (k,) bool), and
    larger markers at d1 and d2 if given: (vertices, faces, face colours)."""
    sphere = trimesh.creation.icosphere(subdivisions=3)
    units = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    units = units / np.linalg.norm(units, axis=1)[:, None]
    castable = np.asarray(castable, dtype=bool).reshape(-1)
    markers = [(unit, 0.045, CASTABLE_COLOUR if good else NOT_CASTABLE_COLOUR)
               for unit, good in zip(np.vstack([units, -units]), np.concatenate([castable, castable]))]
    for side, direction in ((1, direction_1), (2, direction_2)):
        if direction is not None:
            markers.append((np.asarray(direction, dtype=np.float64) / np.linalg.norm(direction), 0.09, DIRECTION_COLOURS[side]))
    meshes, colours = [sphere], [np.tile(SPHERE_COLOUR, (len(sphere.faces), 1))]
    for centre, radius, colour in markers:
        marker = trimesh.creation.icosphere(subdivisions=1, radius=radius).apply_translation(centre * (1 + radius))
        meshes.append(marker)
        colours.append(np.tile(colour, (len(marker.faces), 1)))
    scene = trimesh.util.concatenate(meshes)
    return scene.vertices, scene.faces, np.vstack(colours)


def gauss_sphere_figure(directions: np.ndarray, castable: np.ndarray, direction_1=None, direction_2=None, size: int = 400) -> Figure:
    """The tested directions on the Gauss sphere (seed 002 Fig. 11), seen from +z and from -z, y up.
    Directions have no length: these panels have no scale bar."""
    vertices, faces, colours = gauss_sphere_scene(directions, castable, direction_1, direction_2)
    panels = [Panel(render_view(vertices, faces, colours, fit_view(vertices, eye, size, size, up=(0.0, 1.0, 0.0))), None, title)
              for eye, title in (((0.0, 0.0, -1.0), "seen from +z (x right, y up)"), ((0.0, 0.0, 1.0), "seen from -z (x left, y up)"))]
    swatches = [Swatch("castable direction", CASTABLE_COLOUR), Swatch("not castable", NOT_CASTABLE_COLOUR)]
    swatches += [Swatch(f"d{side}", DIRECTION_COLOURS[side]) for side, direction in ((1, direction_1), (2, direction_2)) if direction is not None]
    return compose(panels, swatches, f"Castable directions: {int(np.sum(castable))} of {len(castable)} tested")


def mold_face_kinds(mold: Mold, half: int, vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(m,) str, a key of :data:`MOLD_COLOURS` for each face of half 1 or 2 given as (vertices, faces) in the assembled pose."""
    local = mold.frame.to_local(vertices[faces].mean(axis=1))
    close = TOLERANCES.distance * max(1.0, float(np.abs(mold.block_size).max()))
    kinds = np.full(len(faces), "cavity", dtype=object)
    for slit in mold.slits:
        inward = slit.face_side * (slit.face_across - local[:, 0])
        along = np.abs(local[:, 1] - slit.centre_up)
        kinds[(inward >= -close) & (inward <= slit.depth + close) & (along <= slit.length / 2 + close)] = "slit"
    outer = ((np.abs(local - mold.block_low) <= close) | (np.abs(local - mold.block_high) <= close)).any(axis=1)
    kinds[outer] = "outer"
    kinds[np.abs(local[:, 2]) <= close] = "parting"
    for key in mold.keys:
        near = np.linalg.norm(local[:, :2] - key.centre, axis=1) <= key.socket_radius + close
        inside = near & (local[:, 2] > close) & (local[:, 2] <= key.height + key.clearance + close)
        kinds[inside] = "socket" if half == 1 else "bump"
    return kinds


def mold_panel(mold: Mold, half: int, title: str) -> tuple[Panel, set]:
    """Half 1 or 2 seen on its parting face (turned :data:`MOLD_VIEW_TILT_DEGREES` about
    the pour direction), the pour direction up; and the kinds of face it has."""
    vertices, faces = to_arrays(mold.half_1 if half == 1 else mold.half_2)
    kinds = mold_face_kinds(mold, half, vertices, faces)
    colours = np.array([MOLD_COLOURS[kind] for kind in kinds])
    tilt = np.radians(MOLD_VIEW_TILT_DEGREES)
    looking = np.cos(tilt) * (mold.frame.normal if half == 1 else -mold.frame.normal) + np.sin(tilt) * mold.frame.across
    view = fit_view(vertices, looking, *PANEL_SIZE, up=mold.frame.up, margin=PANEL_MARGIN)
    return Panel(render_view(vertices, faces, colours, view), view, title, up_label="pour"), set(kinds)


def mold_figure(mold: Mold, half_files: Sequence[Sequence[str]]) -> Figure:
    """Both halves on their parting faces, each titled with its files ``half_files[0]`` (half 1) and ``[1]`` (half 2);
    the legend names the kinds of face the halves have."""
    roles = {1: "removed along d1, key sockets", 2: "removed along d2, key bumps"}
    drawn = [mold_panel(mold, half, f"half_{half}: {', '.join(half_files[half - 1])}\n({roles[half]})") for half in (1, 2)]
    present = set().union(*(kinds for _, kinds in drawn))
    size = " x ".join(f"{value:.3g}" for value in mold.block_size)
    return compose([panel for panel, _ in drawn], [Swatch(MOLD_LABELS[kind], colour) for kind, colour in MOLD_COLOURS.items() if kind in present],
                   f"Mold halves on their parting faces, pour direction up; block {size} mm, part {part_size(mold.state.vertices)}")
