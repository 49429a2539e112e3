"""Points to pin to the cut plane: the ray-midpoint rule and suggested medial points (seed 000 §6.1).

The seed pins points of a medial graph (Q-MAT, not available here) and,
for a clicked point, the point halfway between where a ray through it
enters the shape and where it leaves. The suggestions here approximate the
medial axis with that same rule: from area-uniform surface samples, a ray
goes inward along -N; the midpoint of the chord to the exit is the centre
of a ball touching the surface at both ends, on the medial axis wherever
the part is locally symmetric, and half the chord is that ball's radius.
The suggestions are the centres of the largest such balls, greedily kept
only where they don't overlap a ball already kept: a small set of points
inside the thick parts (body, head, limbs), largest first.
"""

from __future__ import annotations

import manifold3d
import numpy as np
import trimesh

from kernel.core.limits import check_count
from kernel.mesh.manifold import to_manifold

MAXIMUM_SUGGESTED_PINS = 32
"""Most suggested pins. Seed 000 pins a handful of medial points (body, head,
limbs); every pin is a constraint of each ARAP run, and the suggestions come
from 600 probes whose balls must not overlap, so past a few dozen they are
the same ball again, not more of the shape."""


def check_suggestion_count(count, name: str = "count") -> int:
    """``count`` as an int, or :class:`~kernel.core.parameters.ParameterError` naming
    ``name`` unless it is a whole number in 0..:data:`MAXIMUM_SUGGESTED_PINS`."""
    return check_count(name, count, MAXIMUM_SUGGESTED_PINS,
                       advice="kernel.casting.deformation.pins.MAXIMUM_SUGGESTED_PINS: a handful of medial points hold a shape; add --pin for more")


def ray_midpoint(solid: manifold3d.Manifold, origin, direction, reach: float) -> np.ndarray | None:
    """Halfway between where the ray from ``origin`` along ``direction`` first
    enters ``solid`` and where it leaves it next (mm), or ``None`` if it misses.

    Parameters
    ----------
    solid : manifold3d.Manifold
    origin : (3,) float, mm
        A point outside the solid (the eye) or on its surface.
    direction : (3,) float
        The ray's direction (normalized here).
    reach : float, mm
        How far the ray goes.
    """
    origin = np.asarray(origin, dtype=np.float64)
    direction = np.asarray(direction, dtype=np.float64)
    direction = direction / np.linalg.norm(direction)
    hits = solid.ray_cast(tuple(origin), tuple(origin + reach * direction))
    entry = None
    for hit in hits:
        facing = float(np.dot(hit.normal, direction))
        if entry is None and facing < 0:
            entry = np.asarray(hit.position)
        elif entry is not None and facing > 0:
            return 0.5 * (entry + np.asarray(hit.position))
    return None


def suggested_pins(vertices: np.ndarray, faces: np.ndarray, count: int = 5, samples: int = 600, seed: int = 0) -> np.ndarray:
    """Up to ``count`` interior points (k, 3) mm to pin, largest inscribed balls first.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int, outward
    count : int
        Most suggestions, 0..:data:`MAXIMUM_SUGGESTED_PINS`.
    samples : int
        Surface samples whose inward rays probe the medial axis.
    seed : int
        Seed of the sampling.
    """
    count = check_suggestion_count(count)
    samples = check_count("samples", samples, 100_000, 1)
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    solid = to_manifold(vertices, faces, "cast")
    points, face_index = trimesh.sample.sample_surface(mesh, samples, seed=seed)
    inward = -mesh.face_normals[face_index]
    reach = float(np.linalg.norm(np.ptp(vertices, axis=0))) * 2
    centres, radii = [], []
    for point, direction in zip(points, inward):
        start = point - 1e-6 * reach * direction  # just outside, so the first hit is the entry
        midpoint = ray_midpoint(solid, start, direction, reach)
        if midpoint is not None:
            centres.append(midpoint)
            radii.append(float(np.linalg.norm(midpoint - point)))
    order = np.argsort(radii)[::-1]
    kept: list[int] = []
    for index in order:
        if len(kept) == count:
            break
        if all(np.linalg.norm(centres[index] - centres[other]) > radii[index] + radii[other] for other in kept):
            kept.append(index)
    return np.array([centres[index] for index in kept]).reshape(-1, 3)
