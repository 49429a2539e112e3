"""Renders and PNG files: valid PNG, the mesh where it should be, its colours, the camera's up and scale."""

from __future__ import annotations

import struct
import zlib

import numpy as np
import pytest
import trimesh

from kernel.pictures.render import camera_basis, fit_view, render_mesh, render_view, write_png


def _decode_png(data: bytes) -> np.ndarray:
    """Minimal decoder for the 8-bit RGB, unfiltered PNGs that png_bytes writes."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    position, idat, header = 8, b"", None
    while position < len(data):
        (length,) = struct.unpack(">I", data[position : position + 4])
        kind, body = data[position + 4 : position + 8], data[position + 8 : position + 8 + length]
        (crc,) = struct.unpack(">I", data[position + 8 + length : position + 12 + length])
        assert crc == zlib.crc32(kind + body) & 0xFFFFFFFF
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        position += 12 + length
    width, height, depth, colour_type = header[:4]
    assert (depth, colour_type) == (8, 2)
    rows = np.frombuffer(zlib.decompress(idat), dtype=np.uint8).reshape(height, 1 + 3 * width)
    assert (rows[:, 0] == 0).all()
    return rows[:, 1:].reshape(height, width, 3)


def test_png_round_trips_pixels_exactly(tmp_path):
    image = np.random.default_rng(0).integers(0, 256, size=(7, 11, 3), dtype=np.uint8)
    path = write_png(tmp_path / "noise.png", image)
    assert (_decode_png(path.read_bytes()) == image).all()


def test_a_red_box_fills_the_middle_of_a_white_image():
    box = trimesh.creation.box(extents=(1, 1, 1))
    colours = np.tile((1.0, 0.0, 0.0), (len(box.faces), 1))
    image = render_mesh(box.vertices, box.faces, colours, (0, 0, -1), width=100, height=80)
    assert image.shape == (80, 100, 3)
    assert (image[40, 50] == (255, 0, 0)).all()  # the face square to the view, full light
    assert (image[2, 2] == 255).all() and (image[40, 2] == 255).all()  # background beside the square
    red = (image[:, :, 0] > 200) & (image[:, :, 1] < 50)
    assert red.sum() == pytest.approx(0.9 * 80 * 0.9 * 80, rel=0.05)  # a square of 90 % of the height


@pytest.mark.parametrize("up", [(0.0, 0.0, 1.0), (1.0, 1.0, 0.0), (0.3, -0.8, 0.5)])
def test_the_given_up_is_the_image_up_and_the_top_of_the_part_is_at_the_top(up):
    """A 10 x 10 x 40 mm bar along ``up``, its top 4 mm marked red: red only in the top tenth of the bar's rows."""
    up = np.asarray(up) / np.linalg.norm(up)
    frame = np.linalg.svd(up[None])[2]  # rows: up, then two directions across it
    bar = trimesh.creation.box(extents=(40.0, 10.0, 10.0))
    vertices, faces = trimesh.remesh.subdivide_to_size(bar.vertices, bar.faces, 2.0)
    vertices = vertices @ frame  # the box's x along up
    heights = vertices[faces].mean(axis=1) @ up
    colours = np.where((heights > 16.0)[:, None], (1.0, 0.0, 0.0), (0.2, 0.2, 0.9))
    looking = frame[1] + 0.3 * frame[2]  # across the bar, oblique
    view = fit_view(vertices, looking, 200, 300, up=up)
    image = render_view(vertices, faces, colours, view)
    rows = np.nonzero((image < 250).any(axis=2))[0]
    red = np.nonzero((image[:, :, 0] > 60) & (image[:, :, 2] < 20))[0]
    assert len(red) and (red - rows.min()).max() < 0.15 * (rows.max() - rows.min())
    assert rows.max() - rows.min() + 1 == pytest.approx(40.0 * view.pixels_per_mm, abs=2)
    basis = camera_basis(looking, up)
    assert basis @ basis.T == pytest.approx(np.eye(3)) and np.linalg.det(basis) == pytest.approx(1.0)
    assert basis[1] == pytest.approx(up)


def test_view_pixels_map_millimetres_at_the_view_scale():
    box = trimesh.creation.box(extents=(30.0, 10.0, 10.0))
    view = fit_view(box.vertices, (0, 0, -1), 400, 300, up=(0, 1, 0))
    left, right = view.pixels(np.array([[-15.0, 0, 0], [15.0, 0, 0]]))
    assert right[0] - left[0] == pytest.approx(30.0 * view.pixels_per_mm)
    assert right[0] - left[0] == pytest.approx(0.9 * 400)  # the width binds: 90 % of the image
    top = view.pixels(np.array([[0, 5.0, 0]]))[0]
    assert top[1] < view.height / 2  # +y (up) is above the middle row


def test_an_up_along_the_line_of_sight_is_refused():
    with pytest.raises(ValueError, match="up = "):
        camera_basis((0.0, 0.0, -1.0), (0.0, 0.0, 2.0))
