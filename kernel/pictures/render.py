"""Shaded mesh renders from the compiled z-buffer of :mod:`kernel.pictures.raster`, and PNG files.

Orthographic, flat-shaded renders (colours (r, g, b) in 0..1) through a
:class:`View`: a camera fitted to a mesh, whose ``up`` can be fixed (the
pour direction of a mold) and which maps millimetres to pixels, so figures
can draw scale bars and traces over a render (:mod:`kernel.pictures.legends`).
PNGs of bare images are written with the standard library (zlib).
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kernel.core.files import atomic_write
from kernel.mesh.primitives import face_normals
from kernel.pictures.raster import nearest_faces, view_basis

BACKGROUND = (1.0, 1.0, 1.0)
MARGIN = 0.05
"""Share of the image left free around the mesh on each side."""
UP_ALONG_VIEW_SINE = 1e-6
"""An ``up`` closer than this (sine of the angle) to the line of sight leaves the image's up undefined."""


@dataclass(frozen=True)
class View:
    """An orthographic camera: mm in the world to pixels of a (height, width) image.

    Attributes
    ----------
    basis : (3, 3) float
        Rows: the image's right, the image's up, towards the eye (right x up = towards the eye).
    centre : (2,) float, mm
        The point of the view plane (right, up) at the image's centre.
    pixels_per_mm : float
    width, height : int, pixels
    """

    basis: np.ndarray
    centre: np.ndarray
    pixels_per_mm: float
    width: int
    height: int

    def pixels(self, points: np.ndarray) -> np.ndarray:
        """(k, 2) float: column and row (growing downwards) of world points (k, 3) mm,
        in pixel units (pixel (c, r) spans [c, c + 1] x [r, r + 1])."""
        flat = np.asarray(points, dtype=np.float64).reshape(-1, 3) @ self.basis[:2].T
        pixels = (flat - self.centre) * self.pixels_per_mm + (self.width / 2, self.height / 2)
        pixels[:, 1] = self.height - pixels[:, 1]
        return pixels


def camera_basis(view_direction, up=None) -> np.ndarray:
    """(3, 3) rows right, up, towards the eye for an eye looking along ``view_direction``.

    ``up`` (3,) is projected across the line of sight; without it the image's
    up is an arbitrary direction across it.
    """
    towards_eye = view_basis(-np.asarray(view_direction, dtype=np.float64))[2]
    if up is None:
        return view_basis(towards_eye)
    up = np.asarray(up, dtype=np.float64)
    image_up = up - towards_eye * (up @ towards_eye)
    if not np.linalg.norm(image_up) > UP_ALONG_VIEW_SINE * np.linalg.norm(up):
        raise ValueError(f"up = {up.tolist()}: must be a non-zero direction off the view direction "
                         f"{np.asarray(view_direction).tolist()}; pick an up across the line of sight")
    image_up /= np.linalg.norm(image_up)
    return np.array([np.cross(image_up, towards_eye), image_up, towards_eye])


def fit_view(vertices: np.ndarray, view_direction, width: int = 800, height: int = 600, up=None, margin: float = MARGIN) -> View:
    """The :class:`View` along ``view_direction`` (eye towards the mesh) that fits
    ``vertices`` (n, 3) mm in a (height, width) image with ``margin`` (share) free on each side."""
    basis = camera_basis(view_direction, up)
    flat = np.asarray(vertices, dtype=np.float64) @ basis[:2].T
    low, high = flat.min(axis=0), flat.max(axis=0)
    scale = (1 - 2 * margin) * min(width / max(high[0] - low[0], 1e-12), height / max(high[1] - low[1], 1e-12))
    return View(basis, (low + high) / 2, float(scale), int(width), int(height))


def render_view(vertices: np.ndarray, faces: np.ndarray, face_colours: np.ndarray, view: View) -> np.ndarray:
    """Flat-shaded render through ``view``: (height, width, 3) uint8.

    vertices (n, 3) float mm, faces (m, 3) int, face_colours (m, 3) float in 0..1;
    a face square to the line of sight shows its colour exactly, one seen edge-on 35 % of it.
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    pixels = view.pixels(vertices)
    depths = vertices @ view.basis[2]
    owner = nearest_faces(np.ascontiguousarray(pixels[faces]), np.ascontiguousarray(depths[faces]), view.width, view.height)
    shade = 0.35 + 0.65 * np.abs(face_normals(vertices, faces) @ view.basis[2])
    image = np.empty((view.height, view.width, 3))
    image[:] = BACKGROUND
    covered = owner >= 0
    image[covered] = np.asarray(face_colours, dtype=np.float64)[owner[covered]] * shade[owner[covered], None]
    return np.clip(np.round(image * 255), 0, 255).astype(np.uint8)


def render_mesh(
    vertices: np.ndarray,
    faces: np.ndarray,
    face_colours: np.ndarray,
    view_direction,
    width: int = 800,
    height: int = 600,
    up=None,
) -> np.ndarray:
    """Flat-shaded orthographic render, the eye looking along ``view_direction``, fitted to the mesh.

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
    face_colours : (m, 3) float in 0..1
    view_direction : (3,) float
        From the eye towards the mesh.
    up : (3,) float, optional
        The direction shown as the image's up (projected across the line of sight).

    Returns
    -------
    (height, width, 3) uint8
    """
    return render_view(vertices, faces, face_colours, fit_view(vertices, view_direction, width, height, up))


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
