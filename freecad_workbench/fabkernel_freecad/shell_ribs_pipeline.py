"""One reinforcement run, no document changed: :func:`reinforce_shell` gives a :class:`ShellRibsResult`.

App side only (never imports FreeCADGui). Thesis ``003_f7a2dd4ed5d9d5f1`` ch. 3
through the kernel: the problem of §3.4.1 (:mod:`.shell_ribs_supports`), the
field, the cell network and the cell optimization of §3.5-3.7
(:func:`kernel.reinforcement.pipeline.reinforce`), the B-rep solid of §3.7
"Inflation" as a Part shape, and the network drawn as coloured strips.

The kernel's cross-field imports adobe-lagrange, which ships a newer libtbb
than Debian's; FreeCAD loads Debian's (through OCCT) as soon as Part is
imported, after which lagrange can't load. Init.py loads lagrange's libtbb
first (:mod:`.environment`); if that did not happen a run fails with
:data:`TBB_CLASH_HINT`. The stages import the kernel's internals: its façade
:mod:`kernel.shell_ribs` loads build123d and manifold3d, without which a saved
document must still open; only the solid, built in a run, goes through it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import Mesh
import numpy as np
import Part

from kernel.core.progress import Progress, stage
from kernel.reinforcement.pictures import VISIBLE_WIDTH, block_strips, colour_ramp
from kernel.reinforcement.pipeline import Reinforcement, reinforce
from kernel.reinforcement.problem import ShellProblem
from kernel.reinforcement.settings import CellSettings

from fabkernel_freecad.properties import freecad_mesh
from fabkernel_freecad.shape_bridge import to_part_shape
from fabkernel_freecad.shell_ribs_inputs import ShellRibsInputs
from fabkernel_freecad.shell_ribs_supports import shell_problem

PROGRESS_TOTAL = 100
"""The combined progress of a run goes from 0 to this."""
PROGRESS_SHARES = {"mesh": 0.05, "kernel": 0.7, "solid": 0.25}
"""Shares of the progress: meshing the source and the problem, the kernel's three
stages (field, network, cells; each iteration of the cells reported) and the solid."""
TBB_CLASH_HINT = (
    "the rib cross-field can't load adobe-lagrange: FreeCAD loaded Debian's older libtbb (through OCCT) "
    "before lagrange's own; its library must be loaded first, when FreeCAD starts"
)
NETWORK_GAP_SHARE = 0.01
"""The network's strips float this share of h_max above their ribs' tops (0.04 mm for 4 mm
ribs), so that they show over the solid instead of fighting its top faces for the depth buffer."""


def network_strips(reinforcement: Reinforcement) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The cell network's blocks as coloured caps on the ribs, for a mesh object (Fig. 3.28).

    Every block wider than :data:`kernel.reinforcement.pictures.VISIBLE_WIDTH` times the design's
    narrowest (all of positive width when they are equal), as in the design picture, is
    its strip of its triangle (:func:`kernel.reinforcement.pictures.block_strips`, two facets: the
    rib's footprint on that side of its stream), moved along the triangle's normal to
    the top of its rib, ``h_s`` plus its thickness, and :data:`NETWORK_GAP_SHARE` of
    ``h_max`` above it. Its colour is its thickness on a log scale from the thinnest
    shown block to ``h_max`` (:func:`kernel.reinforcement.pictures.colour_ramp`): red is a rib at
    the largest thickness (all of them when every block is, as on the shelf).

    Returns
    -------
    V : (4k, 3) float64, mm
    F : (2k, 3) int64
    colours : (2k, 3) float, 0..1
    """
    design, problem = reinforcement.design, reinforcement.problem
    beams = design.beams
    normalized = design.width / beams.side_height
    narrowest = normalized.min(initial=0.0)
    shown = normalized > 0 if normalized.max(initial=0.0) <= VISIBLE_WIDTH * narrowest else normalized > VISIBLE_WIDTH * narrowest
    corners = beams.vertices[beams.triangles]
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    strips = block_strips(beams.vertices, beams.triangles, normalized)
    lift = problem.shell_thickness + design.thickness + NETWORK_GAP_SHARE * problem.max_thickness
    strips = strips + lift[:, :, None, None] * normals[:, None, None, :]
    picked = np.argwhere(shown)
    quads = strips[picked[:, 0], picked[:, 1]]
    thickness = design.thickness[shown]
    positive = thickness[thickness > 0]
    low, high = (float(positive.min()) if len(positive) else problem.max_thickness), problem.max_thickness
    if high > low:
        shares = (np.log(np.clip(thickness, low, high)) - math.log(low)) / (math.log(high) - math.log(low))
    else:
        shares = np.ones(len(thickness))
    base = 4 * np.arange(len(quads))
    faces = np.vstack([np.column_stack([base, base + 1, base + 2]), np.column_stack([base, base + 2, base + 3])])
    colours = colour_ramp(shares)
    return quads.reshape(-1, 3), faces.astype(np.int64), np.vstack([colours, colours])


@dataclass(frozen=True)
class RibSolid:
    """The reinforced solid of a design, as a Part shape.

    Attributes
    ----------
    shape : Part.Shape
        One solid: the shell slab fused with the ribs.
    volume : float, mm^3
        The kernel's volume of it.
    shell_volume : float, mm^3
    kernel_solid : object
        The kernel's result (:class:`kernel.reinforcement.brep.RibBrep`).
    """

    shape: Part.Shape
    volume: float
    shell_volume: float
    kernel_solid: object


def rib_solid(problem: ShellProblem, reinforcement: Reinforcement, min_feature: float,
              placement: str = "auto") -> RibSolid:
    """The B-rep solid of a reinforcement (:func:`kernel.reinforcement.brep.rib_solid_brep`) as a Part shape.

    Raises
    ------
    ValueError
        A bad ``min_feature`` or ``placement`` (the kernel's message).
    GeometryError
        A rib or the union is invalid (the kernel's message).
    """
    from kernel.shell_ribs import rib_solid_brep  # here: the façade loads build123d, OCP and manifold3d, which opening a document need not wait for

    brep = rib_solid_brep(problem, reinforcement.network, reinforcement.design, min_feature=min_feature,
                          placement=placement)
    return RibSolid(to_part_shape(brep.solid), float(brep.volume), float(brep.shell_volume), brep)


@dataclass(frozen=True)
class ShellRibsResult:
    """A finished reinforcement, not yet in a document.

    Attributes
    ----------
    inputs : ShellRibsInputs
    problem : kernel.reinforcement.problem.ShellProblem
    reinforcement : kernel.reinforcement.pipeline.Reinforcement
    solid : RibSolid
    network : (V, F, colours)
        :func:`network_strips`.
    seconds : float
        Wall time of the whole run (meshing, kernel, solid).
    """

    inputs: ShellRibsInputs
    problem: ShellProblem
    reinforcement: Reinforcement
    solid: RibSolid
    network: tuple
    seconds: float

    @property
    def design(self):
        return self.reinforcement.design

    @property
    def cells(self) -> int:
        return int(len(self.reinforcement.network.cell_sizes))

    def network_mesh(self) -> Mesh.Mesh:
        vertices, faces, _ = self.network
        return freecad_mesh(vertices, faces)

    def network_colours(self) -> list[tuple[float, float, float]]:
        return [tuple(float(value) for value in row) for row in self.network[2]]

    def figures(self) -> dict:
        """The result's key figures (mm^3, N, s), as the ``Result`` properties hold them."""
        design = self.design
        return {
            "rib_volume": float(design.volume),
            "solid_volume": self.solid.volume,
            "shell_volume": self.solid.shell_volume,
            "largest_stress_ratio": float(design.max_stress_ratio),
            "overloaded_blocks": int(design.overloaded),
            "cells": self.cells,
            "network_triangles": int(len(self.reinforcement.network.triangles)),
            "shell_triangles": int(len(self.problem.faces)),
            "supported_vertices": int(len(self.problem.supports)),
            "load_sum": tuple(float(value) for value in self.problem.loads.sum(axis=0)),
            "seconds": self.seconds,
        }


def reinforce_shell(inputs: ShellRibsInputs, progress: Progress | None = None) -> ShellRibsResult:
    """Reinforce the shell of ``inputs``; no document is changed.

    ``progress(done, total, message)`` goes from 0 to :data:`PROGRESS_TOTAL`: meshing,
    the kernel's field, network and each cell iteration, then the solid.

    Raises
    ------
    ShellSourceError, ValueError
        The source or a support can't be used, or an input breaks a kernel rule
        (:func:`shell_problem`; e.g. "supports are missing").
    GeometryError
        The solid could not be built (the kernel's message).
    """
    start = time.perf_counter()
    shares = PROGRESS_SHARES
    kernel_start, solid_start = shares["mesh"], shares["mesh"] + shares["kernel"]
    stage(progress, 0.0, 0.0, PROGRESS_TOTAL)(0, 1, "meshing the shell")
    problem = shell_problem(inputs)
    stage(progress, 0.0, kernel_start, PROGRESS_TOTAL)(1, 1, f"{len(problem.faces)} triangles, {len(problem.supports)} supported vertices")
    settings = replace(CellSettings(), iterations=int(inputs.iterations))
    try:
        reinforcement = reinforce(problem, settings, progress=stage(progress, kernel_start, solid_start, PROGRESS_TOTAL))
    except ImportError as err:
        if "tbb" not in str(err).lower():
            raise
        raise ImportError(TBB_CLASH_HINT + f" ({err})") from err
    stage(progress, solid_start, 1.0, PROGRESS_TOTAL)(0, 1, "solid: sweeping and fusing the ribs")
    solid = rib_solid(problem, reinforcement, inputs.min_feature, inputs.rib_placement)
    network = network_strips(reinforcement)
    stage(progress, solid_start, 1.0, PROGRESS_TOTAL)(1, 1, "done")
    return ShellRibsResult(inputs, problem, reinforcement, solid, network, time.perf_counter() - start)
