"""The shell to reinforce as the triangle mesh ``(V, F)`` in mm the kernel needs.

App side only (never imports FreeCADGui). A ``Mesh::Feature`` gives its facets
(placement applied); faces of a Part shape (the listed ones, or all of them)
are meshed by FreeCAD's MeshPart (Mefisto) into triangles of at most the mesh
size, because OCCT's own tessellation leaves a plane as two triangles.
Vertices at one position are merged, so the kernel sees one connected shell.
"""

from __future__ import annotations

import math

import numpy as np
import Part

from fabkernel_freecad.properties import topology_arrays
from fabkernel_freecad.shell_ribs_inputs import ShellSourceError


def is_mesh_source(obj) -> bool:
    """True for a Mesh::Feature with facets."""
    return obj is not None and obj.isDerivedFrom("Mesh::Feature") and obj.Mesh.CountFacets > 0


def has_faces(obj) -> bool:
    """True for an object with a Part shape that has faces."""
    shape = getattr(obj, "Shape", None)
    return isinstance(shape, Part.Shape) and not shape.isNull() and len(shape.Faces) > 0


def face_names(names) -> tuple[str, ...]:
    """The ``"Face<i>"`` among sub-element names, in order, once each."""
    faces = [name for name in names if name.startswith("Face") and name[4:].isdigit()]
    return tuple(dict.fromkeys(faces))


def selected_faces(source, names) -> list:
    """The Part faces ``"Face<i>"`` (1-based) of ``source``'s shape, in the order of ``names``."""
    shape = source.Shape
    faces = []
    for name in names:
        if not (name.startswith("Face") and name[4:].isdigit() and 1 <= int(name[4:]) <= len(shape.Faces)):
            raise ShellSourceError(f"{source.Label}: {name} is not one of its {len(shape.Faces)} faces")
        faces.append(shape.getElement(name))
    return faces


def shell_mesh(source, shell_faces=(), mesh_size: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """The shell as a triangle mesh in mm, vertices at the same position merged.

    Parameters
    ----------
    source : Mesh::Feature or an object with a Part shape
        A mesh gives its facets (placement applied); a Part shape the listed
        faces (all when ``shell_faces`` is empty), meshed by MeshPart's Mefisto
        with triangle edges of at most ``mesh_size``, placement applied.
    shell_faces : sequence of str
        ``"Face<i>"`` (1-based) of a Part source.
    mesh_size : float, mm

    Returns
    -------
    vertices : (n, 3) float64, mm
    faces : (m, 3) int64, oriented like the source's faces

    Raises
    ------
    ShellSourceError
        No source, no facets or faces, a listed face that is not one of the shape's.
    """
    from kernel.mesh.io import merged

    if source is None:
        raise ShellSourceError("no Source: link a mesh, a shell or faces of a Part shape to reinforce")
    if source.isDerivedFrom("Mesh::Feature"):
        if source.Mesh.CountFacets == 0:
            raise ShellSourceError(f"{source.Label}: the mesh has no facets")
        vertices, faces = topology_arrays(*source.Mesh.Topology)
    else:
        if not has_faces(source):
            raise ShellSourceError(f"{source.Label}: has no faces to reinforce")
        if not (math.isfinite(mesh_size) and mesh_size > 0):
            raise ShellSourceError(f"mesh size {mesh_size!r} mm: must be a positive length")
        import MeshPart

        chosen = selected_faces(source, shell_faces) if shell_faces else list(source.Shape.Faces)
        mesh = MeshPart.meshFromShape(Shape=Part.Compound(chosen), MaxLength=float(mesh_size))
        if mesh.CountFacets == 0:
            raise ShellSourceError(f"{source.Label}: meshing its faces gave no triangles")
        vertices, faces = topology_arrays(*mesh.Topology)
    mesh = merged(vertices, faces)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    faces = faces[(faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 2] != faces[:, 0])]
    return np.asarray(mesh.vertices, dtype=np.float64), faces
