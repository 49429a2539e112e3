"""Pictures a mold maker looks at: shaded mesh renders and Gauss-sphere plots, as PNG.

Orthographic, flat-shaded renders from the compiled z-buffer of
:mod:`kernel.raster`, written as PNG with the standard library (zlib), so
no plotting dependency is needed. Colours are (r, g, b) in 0..1.
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np
import trimesh

from kernel.export import atomic_write
from kernel.parting import face_normals, view_basis
from kernel.raster import nearest_faces

BACKGROUND = (1.0, 1.0, 1.0)
MARGIN = 0.05
"""Share of the image left free around the mesh on each side."""


def render_mesh(
    vertices: np.ndarray,
    faces: np.ndarray,
    face_colours: np.ndarray,
    view_direction,
    width: int = 800,
    height: int = 600,
) -> np.ndarray:
    """Flat-shaded orthographic render, the eye looking along ``view_direction``.

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
    face_colours : (m, 3) float in 0..1
    view_direction : (3,) float
        From the eye towards the mesh.

    Returns
    -------
    (height, width, 3) uint8
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    basis = view_basis(-np.asarray(view_direction, dtype=np.float64))  # basis[2] points at the eye
    projected = vertices @ basis.T
    flat = projected[:, :2]
    low, high = flat.min(axis=0), flat.max(axis=0)
    scale = (1 - 2 * MARGIN) * min(width / max(high[0] - low[0], 1e-12), height / max(high[1] - low[1], 1e-12))
    centre = (low + high) / 2
    pixels = (flat - centre) * scale + (width / 2, height / 2)
    pixels[:, 1] = height - pixels[:, 1]  # image rows grow downwards
    owner = nearest_faces(np.ascontiguousarray(pixels[faces]), np.ascontiguousarray(projected[faces, 2]), width, height)
    shade = 0.35 + 0.65 * np.abs(face_normals(vertices, faces) @ basis[2])
    image = np.empty((height, width, 3))
    image[:] = BACKGROUND
    covered = owner >= 0
    image[covered] = np.asarray(face_colours, dtype=np.float64)[owner[covered]] * shade[owner[covered], None]
    return np.clip(np.round(image * 255), 0, 255).astype(np.uint8)


def png_bytes(image: np.ndarray) -> bytes:
    """PNG file content of an (h, w, 3) uint8 image (8-bit RGB, no filtering)."""
    height, width, _ = image.shape
    rows = b"".join(b"\x00" + image[row].tobytes() for row in range(height))

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(rows, 6)) + chunk(b"IEND", b"")


def write_png(path: Path, image: np.ndarray) -> Path:
    """Write ``image`` (h, w, 3) uint8 as a PNG, atomically."""
    data = png_bytes(image)
    return atomic_write(Path(path), lambda temporary: temporary.write_bytes(data))


def side_by_side(*images: np.ndarray) -> np.ndarray:
    """Images of equal height joined left to right."""
    return np.concatenate(images, axis=1)


def gauss_sphere_image(directions: np.ndarray, castable: np.ndarray, size: int = 400) -> np.ndarray:
    """Gauss sphere of tested directions (seed 002 Fig. 11): castable green, not red.

    Both ends of each direction are marked (a two-part mold pulls both ways).
    Two views side by side: from +z and from -z.

    Parameters
    ----------
    directions : (k, 3) float
    castable : (k,) bool

    Returns
    -------
    (size, 2 * size, 3) uint8
    """
    sphere = trimesh.creation.icosphere(subdivisions=3)
    marker = trimesh.creation.icosphere(subdivisions=1, radius=0.045)
    units = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    units = units / np.linalg.norm(units, axis=1)[:, None]
    castable = np.asarray(castable, dtype=bool).reshape(-1)
    meshes, colours = [sphere], [np.full((len(sphere.faces), 3), 0.85)]
    for unit, good in zip(np.vstack([units, -units]), np.concatenate([castable, castable])):
        meshes.append(marker.copy().apply_translation(unit))
        colours.append(np.tile((0.15, 0.7, 0.2) if good else (0.85, 0.15, 0.1), (len(marker.faces), 1)))
    scene = trimesh.util.concatenate(meshes)
    face_colours = np.vstack(colours)
    views = [render_mesh(scene.vertices, scene.faces, face_colours, view, size, size) for view in ((0, 0, -1), (0, 0, 1))]
    return side_by_side(*views)
