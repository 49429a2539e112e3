"""What the castability deformation can't fix, found before it loops in vain (seed 000 §7.1).

- *Air pockets*: a region of space on one side of the cut plane, enclosed
  by the cast and the plane (an upturned cup standing on the plane). The
  mold half would need a core inside the cast; no rotation removes it.
  Found as the pieces of (box side - cast) that don't reach the box.
- *Linked parts*: two connected parts of the cast that are linked, as two
  tori in a Hopf link. In a castable state each side of the plane is a
  height field over the section, so the cast is a thickened planar region
  and its parts can't be linked: no plane and no deformation helps. Found
  by the Gauss linking number of the loops where each part's own
  principal plane cuts it (a torus cut through its equator gives its two
  rim circles, each linked once with a torus through its hole).
"""

from __future__ import annotations

import manifold3d
import numpy as np
import trimesh

from kernel.casting.analysis.castability import CastState
from kernel.mesh.manifold import to_manifold

POCKET_VOLUME = 1e-3
"""mm^3: enclosed regions smaller than this are numerical slivers, not pockets."""


def air_pockets(state: CastState) -> list[tuple[int, float]]:
    """The enclosed air pockets as (side 1 or 2, volume mm^3), largest first."""
    cast = to_manifold(state.vertices, state.faces, "cast")
    low, high = state.vertices.min(axis=0) - 1.0, state.vertices.max(axis=0) + 1.0
    box = manifold3d.Manifold.cube(tuple(high - low)).translate(tuple(low))
    pockets = []
    for side, normal, offset in ((1, state.plane_normal, state.plane_offset), (2, -state.plane_normal, -state.plane_offset)):
        space = box.trim_by_plane(tuple(normal), offset) - cast
        volumes = sorted((piece.volume() for piece in space.decompose()), reverse=True)
        pockets += [(side, volume) for volume in volumes[1:] if volume > POCKET_VOLUME]
    return sorted(pockets, key=lambda pocket: -pocket[1])


def _loops(segments: np.ndarray, digits: int = 6) -> list[np.ndarray]:
    """Closed polylines (k, 3) chained from oriented segments (m, 2, 3) that meet end to start."""
    keys = [tuple(np.round(point, digits)) for point in segments.reshape(-1, 3)]
    following = {keys[2 * index]: index for index in range(len(segments))}
    unused, loops = set(range(len(segments))), []
    while unused:
        index = unused.pop()
        loop = [segments[index, 0]]
        while True:
            loop.append(segments[index, 1])
            index = following.get(keys[2 * index + 1])
            if index is None or index not in unused:
                break
            unused.discard(index)
        if index is not None and len(loop) > 3:
            loops.append(np.array(loop[:-1]))
    return loops


def _oriented_section(mesh: trimesh.Trimesh, normal: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """Section segments (m, 2, 3) oriented along normal x face normal (loops run consistently)."""
    segments, face_index = trimesh.intersections.mesh_plane(mesh, normal, origin, return_faces=True)
    along = np.cross(normal, mesh.face_normals[face_index])
    flip = np.einsum("ij,ij->i", segments[:, 1] - segments[:, 0], along) < 0
    segments[flip] = segments[flip][:, ::-1]
    return segments


def linking_number(loop_a: np.ndarray, loop_b: np.ndarray) -> float:
    """Gauss linking number of two closed polylines (k, 3), (l, 3): an integer up to rounding.

    The exact per-segment-pair solid angles of Klenin and Langowski (2000).
    """
    p1, p2 = loop_a, np.roll(loop_a, -1, axis=0)
    q1, q2 = loop_b, np.roll(loop_b, -1, axis=0)
    p1, p2 = p1[:, None], p2[:, None]
    r13, r14, r23, r24 = q1[None] - p1, q2[None] - p1, q1[None] - p2, q2[None] - p2

    def unit_cross(a, b):
        cross = np.cross(a, b)
        return cross / np.maximum(np.linalg.norm(cross, axis=-1, keepdims=True), 1e-300)

    n1, n2, n3, n4 = unit_cross(r13, r14), unit_cross(r14, r24), unit_cross(r24, r23), unit_cross(r23, r13)
    dot = lambda a, b: np.clip(np.einsum("...i,...i->...", a, b), -1.0, 1.0)  # noqa: E731
    solid = np.arcsin(dot(n1, n2)) + np.arcsin(dot(n2, n3)) + np.arcsin(dot(n3, n4)) + np.arcsin(dot(n4, n1))
    sign = np.sign(np.einsum("...i,...i->...", np.cross((q2 - q1)[None], p2 - p1), r13))
    return float((solid * sign).sum() / (4 * np.pi))


def _part_loops(part: trimesh.Trimesh) -> list[np.ndarray]:
    centre = part.vertices.mean(axis=0)
    thinnest = np.linalg.svd(part.vertices - centre, full_matrices=False)[2][2]
    return _loops(_oriented_section(part, thinnest, centre))


def linked_parts(vertices: np.ndarray, faces: np.ndarray) -> list[tuple[int, int]]:
    """Pairs of connected parts (indices in :meth:`trimesh.Trimesh.split` order) that are linked."""
    parts = trimesh.Trimesh(vertices, faces, process=False).split(only_watertight=False)
    with_handles = [index for index, part in enumerate(parts) if part.euler_number < 2]
    loops = {index: _part_loops(parts[index]) for index in with_handles}
    linked = []
    for position, first in enumerate(with_handles):
        for second in with_handles[position + 1:]:
            if any(abs(linking_number(a, b)) > 0.5 for a in loops[first] for b in loops[second]):
                linked.append((first, second))
    return linked


def limitations(state: CastState) -> list[str]:
    """The §7.1 limitations found on a state, in words (empty when none)."""
    found = []
    linked = linked_parts(state.vertices, state.faces)
    if linked:
        found.append(f"{len(linked)} pairs of linked parts (like two tori in a Hopf link): no cut plane and no deformation can make this castable in a two-piece mold")
    pockets = air_pockets(state)
    if pockets:
        described = ", ".join(f"{volume:.3g} mm^3 on side {side}" for side, volume in pockets)
        found.append(f"{len(pockets)} air pockets enclosed by the cast and the plane ({described}): rotations can't open them; move the plane or pin the shape")
    return found

