"""What a rib reinforcement of a shell reads, as plain values: :class:`ShellRibsInputs`.

App side only (never imports FreeCADGui). The FabShellRibs feature's properties
(:mod:`fabkernel_freecad.shell_ribs_feature`) and the Reinforce shell panel both
fill one of these; the stages that follow (:mod:`.shell_ribs_mesh`,
:mod:`.shell_ribs_supports`, :mod:`.shell_ribs_pipeline`) read nothing else, so
a run is the same from a document or from the panel.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from kernel.reinforcement.settings import PRINTABLE_WALL, CellSettings, Material

TOTAL_FORCE, FORCE_PER_AREA, PRESSURE, NO_LOAD = "Total force", "Force per area", "Pressure along normals", "None"
LOAD_KINDS = (TOTAL_FORCE, FORCE_PER_AREA, PRESSURE, NO_LOAD)
"""``LoadKind`` values: ``TotalForce`` N or ``ForcePerArea`` N/mm^2 along ``LoadDirection``,
``ForcePerArea`` along the vertex normals, or no surface load (gravity alone)."""

MESH_SIZE_SHARE = 0.2
"""A Part shape is meshed with triangle edges of at most this share of the cell size H
(when ``MeshSize`` is 0): 1.6 mm for the shelf's H = 8 mm, about the 2,400 triangles
of thesis Table 3.1 (the shelf comes out at ~1,900)."""


class ShellSourceError(ValueError):
    """The source can't be reinforced: no mesh or faces, or a picked element is not usable."""


@dataclass(frozen=True)
class ShellRibsInputs:
    """Everything a reinforcement reads, as plain values (mm, N, MPa, kg/m^3).

    Attributes
    ----------
    source : Mesh::Feature or an object with a Part shape
    shell_faces : tuple of str
        ``"Face<i>"`` of a Part source; empty: all its faces.
    mesh_size : float, mm
        Largest triangle edge when a Part source is meshed; 0: ``MESH_SIZE_SHARE * cell_size``.
    support_elements : tuple of (object, tuple of str)
        Picked edges, faces or vertices of Part objects; the shell's vertices on them are fixed.
    support_boundary : bool
        Fix every boundary vertex.
    support_loop_points : tuple of (3,) float, mm
        Fix the boundary loop nearest to each point.
    support_plane_points, support_plane_normals : tuple of (3,) float
        Fix the vertices within ``support_plane_tolerance`` (mm) of each plane.
    load_faces : tuple of str
        ``"Face<i>"`` of a Part source that carry the load; empty: the whole shell.
    load_kind : str
        One of :data:`LOAD_KINDS`.
    total_force : float, N
    force_per_area : float, N/mm^2 (MPa)
    load_direction : (3,) float
    gravity_density : float, kg/m^3
        0: no weight.
    gravity_thickness : float, mm
        0: the shell thickness.
    gravity_direction : (3,) float
    youngs_modulus, allowed_stress : float, MPa
    shell_thickness, max_thickness, min_thickness, cell_size, min_feature : float, mm
    rib_placement : str
        One of :data:`kernel.reinforcement.settings.PLACEMENTS`: where the ribs sit across the shell.
    iterations : int
        Largest number of local-global iterations of the cell optimization.
    """

    source: object = None
    shell_faces: tuple = ()
    mesh_size: float = 0.0
    support_elements: tuple = ()
    support_boundary: bool = False
    support_loop_points: tuple = ()
    support_plane_points: tuple = ()
    support_plane_normals: tuple = ()
    support_plane_tolerance: float = 0.01
    load_faces: tuple = ()
    load_kind: str = TOTAL_FORCE
    total_force: float = 20.0
    force_per_area: float = 0.001
    load_direction: tuple = (0.0, 0.0, -1.0)
    gravity_density: float = 0.0
    gravity_thickness: float = 0.0
    gravity_direction: tuple = (0.0, 0.0, -1.0)
    youngs_modulus: float = field(default_factory=lambda: Material().youngs_modulus)
    allowed_stress: float = field(default_factory=lambda: Material().allowed_stress)
    shell_thickness: float = 1.0
    max_thickness: float = 4.0
    min_thickness: float = 0.0
    cell_size: float = 8.0
    min_feature: float = PRINTABLE_WALL
    rib_placement: str = "auto"
    iterations: int = field(default_factory=lambda: CellSettings().iterations)

    def with_(self, **changes) -> ShellRibsInputs:
        return replace(self, **changes)

    @property
    def source_label(self) -> str:
        return self.source.Label if self.source is not None else "no source"

    @property
    def meshing_size(self) -> float:
        """mm: the largest triangle edge a Part source is meshed with."""
        return self.mesh_size if self.mesh_size > 0 else MESH_SIZE_SHARE * self.cell_size
