"""Rib reinforcement of shells (thesis 003 ch. 3): the façade of :mod:`kernel.reinforcement`.

A :class:`ShellProblem` (a shell surface, its thickness, supports and loads)
goes through :func:`reinforce` (stress-optimal cross-field, cell network,
local-global cell optimization) to a :class:`Reinforcement`; its ribs become
one valid B-rep solid (:func:`rib_solid_brep`, for STEP) or one watertight
mesh (:func:`rib_solid_mesh`, for STL and 3MF), both from the same sections.
:func:`write_reinforcement` writes the solids, pictures and JSON report the
command line writes. The samples of the thesis figures (:func:`shelf`,
:func:`bowl`, ...) are ready-made problems. Scripts, the command line and the
workbench import from here; the internals never do. Importing this module
loads build123d and manifold3d.
"""

from __future__ import annotations

from kernel.reinforcement.brep import RibBrep, rib_solid_brep, write_step
from kernel.reinforcement.mesh import RibMesh, rib_solid_mesh
from kernel.reinforcement.output import reinforcement_files, ribs_report, write_reinforcement
from kernel.reinforcement.pictures import write_design_plots
from kernel.reinforcement.pipeline import Reinforcement, reinforce
from kernel.reinforcement.placement import rib_placement
from kernel.reinforcement.problem import (
    STANDARD_GRAVITY,
    ShellProblem,
    area_load,
    boundary_loop_vertices,
    boundary_loops,
    gravity_load,
    point_load,
    vertex_areas,
    vertices_near_plane,
)
from kernel.reinforcement.sections import RIB_SECTION_TOLERANCES, RibSectionTolerances
from kernel.reinforcement.settings import PLA, PLACEMENTS, PRINTABLE_WALL, SOLID_SUFFIXES, CellSettings, Material
from kernel.reinforcement.streams import RibStream, check_min_feature, rib_streams
from kernel.samples.shells import bowl, cantilever_plate, pipe, shelf

__all__ = [
    # the problem: shell, material, supports and loads
    "PLA",
    "STANDARD_GRAVITY",
    "Material",
    "ShellProblem",
    "area_load",
    "boundary_loop_vertices",
    "boundary_loops",
    "gravity_load",
    "point_load",
    "vertex_areas",
    "vertices_near_plane",
    # sample problems of the thesis figures
    "bowl",
    "cantilever_plate",
    "pipe",
    "shelf",
    # settings
    "PLACEMENTS",
    "PRINTABLE_WALL",
    "CellSettings",
    "RIB_SECTION_TOLERANCES",
    "RibSectionTolerances",
    "check_min_feature",
    # the optimization
    "Reinforcement",
    "reinforce",
    # the solids
    "RibBrep",
    "RibMesh",
    "RibStream",
    "rib_placement",
    "rib_solid_brep",
    "rib_solid_mesh",
    "rib_streams",
    # writing
    "SOLID_SUFFIXES",
    "reinforcement_files",
    "ribs_report",
    "write_design_plots",
    "write_reinforcement",
    "write_step",
]
