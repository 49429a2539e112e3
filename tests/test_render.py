"""Renders and PNG files: valid PNG, the mesh where it should be, its colours."""

from __future__ import annotations

import struct
import zlib

import numpy as np
import pytest
import trimesh

from kernel.render import gauss_sphere_image, png_bytes, render_mesh, write_png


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


def test_gauss_sphere_marks_castable_green_and_the_rest_red():
    image = gauss_sphere_image(np.array([[0, 0, 1.0], [1.0, 0, 0]]), np.array([True, False]), size=200)
    assert image.shape == (200, 400, 3)
    green = (image[:, :, 1] > 120) & (image[:, :, 0] < 80)
    red = (image[:, :, 0] > 150) & (image[:, :, 1] < 60)
    assert green[:, :200].any() and red.any()
    assert png_bytes(image)[:4] == b"\x89PNG"
