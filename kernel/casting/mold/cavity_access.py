"""Every cavity poured: the cast's bodies, and a flood from outside through the channels.

A cast may hold several bodies (connected pieces of its surface, issue 20); each
needs its own way in. A body with an inner surface (a hollow shell) has no
two-piece mold: its void would be a core held by nothing, so :func:`cast_bodies`
refuses it. :func:`cavity_access` checks a built mold independently of how its
channels were laid out: the empty space of the closed mold (the block minus both
halves, manifold3d booleans) splits into connected pieces (``decompose``: the
flood fill from every point of the space), a piece is reached from outside when
part of its surface, of positive area, lies on the block's outer faces (a spout's
or vent's mouth), and each body must lie in a reached piece. Pieces that hold no
body are the air gaps between the keys' bumps and sockets, sealed once the mold
is closed: they are reported, not refused.
"""

from __future__ import annotations

from dataclasses import dataclass

import manifold3d
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from kernel.core.errors import GeometryError
from kernel.core.tolerances import TOLERANCES
from kernel.mesh.manifold import checked, solid_pieces, to_arrays
from kernel.mesh.primitives import face_areas, face_normals, signed_volume

MINIMUM_OPENING_AREA_MM2 = 1e-3
"""mm^2: a piece of the mold's empty space is open to the outside when at least this
much of its surface lies on the block's outer faces. Where the halves meet, booleans
can leave zero-thickness slivers whose faces on the block have no area (about 1e-12
mm^2); the narrowest channel the kernel makes (8 sides, 0.1 mm radius) opens 0.03 mm^2."""

BODY_INSIDE_SHARE = 1e-6
"""A body lies in a piece of the empty space when at most this share of its volume
lies outside the piece (boolean rounding, about 1e-12 of it)."""

PROBE_DEPTH_SHARE = 0.25
"""The probe that finds a body's piece reaches this share of the shortest edge of the
body's largest face into it: small enough to fit under a face of any body that is
not thinner than its faces are long (else the whole body is the probe)."""


def _face_components(faces: np.ndarray, vertex_count: int) -> np.ndarray:
    """(m,) int: the connected piece of the surface each face belongs to (faces sharing a vertex are connected)."""
    rows = np.concatenate([faces[:, 0], faces[:, 1]])
    columns = np.concatenate([faces[:, 1], faces[:, 2]])
    graph = coo_matrix((np.ones(len(rows)), (rows, columns)), shape=(vertex_count, vertex_count))
    _, labels = connected_components(graph, directed=False)
    _, pieces = np.unique(labels[faces[:, 0]], return_inverse=True)
    return pieces.reshape(-1)


def _extent(vertices: np.ndarray) -> str:
    size = np.ptp(vertices, axis=0)
    return " x ".join(f"{value:.3g}" for value in size) + " mm"


def cast_bodies(vertices: np.ndarray, faces: np.ndarray) -> list[np.ndarray]:
    """The cast's bodies: face indices of each connected piece of its surface, largest first.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int, outward

    Raises
    ------
    GeometryError
        A piece of the surface is an inner one (it encloses negative volume):
        the cast is a hollow shell, whose void a two-piece mold can't hold.
    """
    vertices, faces = np.asarray(vertices, dtype=np.float64), np.asarray(faces)
    labels = _face_components(faces, len(vertices))
    bodies = [np.flatnonzero(labels == label) for label in range(labels.max() + 1)]
    volumes = [signed_volume(vertices, faces[body]) for body in bodies]
    order = np.argsort(volumes)[::-1]
    inner = [index for index in order if volumes[index] < 0]
    if inner:
        void = faces[bodies[inner[0]]]
        raise GeometryError(
            f"the cast is hollow: {len(inner)} of its {len(bodies)} surface pieces are inner surfaces (voids; the largest "
            f"encloses {-volumes[inner[0]]:.4g} mm^3 and is {_extent(vertices[void.reshape(-1)])}); a two-piece mold can't "
            "hold the core a void needs. Fill the void (delete its inner surface) or cast the shell in pieces")
    return [bodies[index] for index in order]


@dataclass(frozen=True)
class BodyAccess:
    """How one cast body is reached in the closed mold.

    Attributes
    ----------
    name : str
        E.g. ``"body 2"`` or ``"cavity 3, body 1"``.
    volume : float, mm^3
        The body's volume.
    opening_area : float, mm^2
        Area of the outer faces of the block covered by the piece of empty space
        the body lies in (0 when it lies in none, or in a sealed one).
    """

    name: str
    volume: float
    opening_area: float

    @property
    def reachable(self) -> bool:
        """True when the body's piece of empty space opens on the block's outside."""
        return self.opening_area >= MINIMUM_OPENING_AREA_MM2


@dataclass(frozen=True)
class CavityAccess:
    """The flood of a closed mold's empty space from outside.

    Attributes
    ----------
    bodies : tuple of BodyAccess
    pieces : int
        Connected pieces of the empty space inside the block.
    sealed_volume : float, mm^3
        Volume of the pieces that are closed to the outside and hold no body
        (the key gaps).
    """

    bodies: tuple
    pieces: int
    sealed_volume: float

    @property
    def reachable(self) -> bool:
        """True when every body lies in a piece open to the outside."""
        return all(body.reachable for body in self.bodies)

    def report(self) -> dict:
        """JSON-ready figures (mm^2, mm^3)."""
        return {"pieces": self.pieces, "sealed_volume_mm3": self.sealed_volume,
                "bodies": [{"name": body.name, "volume_mm3": body.volume, "opening_area_mm2": body.opening_area,
                            "reachable": body.reachable} for body in self.bodies]}


def _block_planes(block: manifold3d.Manifold) -> np.ndarray:
    """(k, 4) unit outward normal and offset of each face plane of a convex block."""
    vertices, faces = to_arrays(block)
    normals = face_normals(vertices, faces)
    planes = np.column_stack([normals, np.einsum("ij,ij->i", normals, vertices[faces[:, 0]])])
    return np.unique(np.round(planes, 9), axis=0)


def opening_area(piece: manifold3d.Manifold, planes: np.ndarray) -> float:
    """mm^2 of ``piece``'s surface lying on the block's face ``planes`` ((k, 4), outward), facing out."""
    vertices, faces = to_arrays(piece)
    corners = vertices[faces]
    areas, normals = face_areas(vertices, faces), face_normals(vertices, faces)
    total = 0.0
    for plane in planes:
        on = np.all(np.abs(corners @ plane[:3] - plane[3]) <= TOLERANCES.distance, axis=1)
        total += float(areas[on & (normals @ plane[:3] > 0.5)].sum())
    return total


def _inside(solid: manifold3d.Manifold, container: manifold3d.Manifold) -> bool:
    """Whether ``solid`` lies in ``container`` (to :data:`BODY_INSIDE_SHARE` of its volume)."""
    return (solid - container).volume() <= BODY_INSIDE_SHARE * solid.volume()


def _probe(body: manifold3d.Manifold) -> manifold3d.Manifold:
    """A small solid inside ``body``: a tetrahedron under its largest face, as deep as
    :data:`PROBE_DEPTH_SHARE` of that face's shortest edge; ``body`` itself when the
    body is too thin there. One of its points tells which piece of the empty
    space the connected body lies in, at the cost of a boolean with a few faces."""
    vertices, faces = to_arrays(body)
    largest = int(np.argmax(face_areas(vertices, faces)))
    triangle, normal = vertices[faces[largest]], face_normals(vertices, faces[largest:largest + 1])[0]
    depth = PROBE_DEPTH_SHARE * float(np.linalg.norm(triangle - np.roll(triangle, 1, axis=0), axis=1).min())
    centre = triangle.mean(axis=0)
    base = centre + 0.5 * (triangle - centre) - 0.1 * depth * normal
    probe = manifold3d.Manifold.hull_points(np.vstack([base, centre - depth * normal]))
    return probe if _inside(probe, body) else body


def _holder(body: manifold3d.Manifold, pieces: list[manifold3d.Manifold]) -> int | None:
    """Index of the piece ``body`` (connected) lies in, or None."""
    low, high = np.asarray(body.bounding_box()[:3]), np.asarray(body.bounding_box()[3:])
    probe = _probe(body)
    for index, piece in enumerate(pieces):
        box = np.asarray(piece.bounding_box())
        if np.all(box[:3] <= low + TOLERANCES.distance) and np.all(high <= box[3:] + TOLERANCES.distance) and _inside(probe, piece):
            return index
    return None


def cavity_access(block: manifold3d.Manifold, halves: list[manifold3d.Manifold], bodies: dict[str, manifold3d.Manifold]) -> CavityAccess:
    """Flood the closed mold's empty space from outside and find each body in it.

    Parameters
    ----------
    block : manifold3d.Manifold
        The uncut block (convex: its faces are the mold's outside).
    halves : list of manifold3d.Manifold
        The mold's parts as they close.
    bodies : dict of str to manifold3d.Manifold
        Each cast body where it is cast, by name.
    """
    empty = checked(manifold3d.Manifold.batch_boolean([block, *halves], manifold3d.OpType.Subtract), "the mold's empty space")
    pieces = solid_pieces(empty, TOLERANCES.interference_volume)
    planes = _block_planes(block)
    openings = [opening_area(piece, planes) for piece in pieces]
    holders = {name: _holder(body, pieces) for name, body in bodies.items()}
    entries = tuple(BodyAccess(name, float(body.volume()), 0.0 if holders[name] is None else openings[holders[name]])
                    for name, body in bodies.items())
    held = set(holders.values())
    sealed = sum(float(piece.volume()) for index, piece in enumerate(pieces)
                 if index not in held and openings[index] < MINIMUM_OPENING_AREA_MM2)
    return CavityAccess(entries, len(pieces), sealed)


def check_reachable(access: CavityAccess) -> None:
    """Raise :class:`GeometryError` naming every body no channel reaches from outside."""
    sealed = [body for body in access.bodies if not body.reachable]
    if sealed:
        names = ", ".join(f"{body.name} ({body.volume:.4g} mm^3)" for body in sealed)
        raise GeometryError(f"sealed cavity: {names} can't be poured, no channel reaches it from outside the block; "
                            "no mold written. Move the bodies apart or mold them separately")
