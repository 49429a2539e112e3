"""Tests of the rib-reinforcement pictures and the bitmap labels."""

from __future__ import annotations

import numpy as np
import pytest

from kernel.samples import shells as shell_samples
from kernel.pictures.pixel_font import text_mask, text_width
from kernel.reinforcement.cells import optimize_cells
from kernel.reinforcement.pictures import (
    RAMP,
    block_strips,
    colour_ramp,
    design_picture,
    field_picture,
    volume_chart,
    write_design_plots,
)


@pytest.fixture(scope="module")
def design():
    problem = shell_samples.shelf(resolution=0.25)
    return optimize_cells(problem, shell_samples.grid_cell_network(problem))


def test_block_strips_cover_the_volume_formula_areas():
    """A strip of share y covers (2 - y) y of the triangle's area: the area factor of (3.1)."""
    vertices = np.array([[0, 0, 0], [4, 0, 0], [1, 3, 0.0]])
    shares = np.array([[0.3, 0.1, 0.5]])
    strips = block_strips(vertices, np.array([[0, 1, 2]]), shares)
    for side in range(3):
        quad = strips[0, side]
        area = 0.5 * np.linalg.norm(np.cross(quad[1] - quad[0], quad[2] - quad[0])) \
            + 0.5 * np.linalg.norm(np.cross(quad[2] - quad[0], quad[3] - quad[0]))
        y = shares[0, side]
        assert area == pytest.approx((2 - y) * y * 6.0)


def test_design_picture_shows_the_ribs_in_the_ramp_colours(design):
    image = design_picture(design, size=300)
    assert image.shape[0] == 300 and image.dtype == np.uint8
    picture = image[:, :300].reshape(-1, 3).astype(int)
    grey = np.round(np.array([0.82] * 3) * 255)
    assert np.any(np.abs(picture - grey).max(axis=1) <= 80)  # the shell (shaded grey)
    coloured = np.abs(picture[:, 0] - picture[:, 2]) > 60  # blue or red blocks, not grey or white
    assert 0 < coloured.mean() < 0.5


def test_colour_ramp_ends():
    np.testing.assert_allclose(colour_ramp(np.array([0.0, 1.0, 2.0])), RAMP[[0, -1, -1]])


def test_field_picture_draws_crosses_and_salient_faces():
    vertices, faces = shell_samples.grid_plate(40, 20, 8, 4)
    directions = np.tile([1.0, 0.0, 0.0], (len(faces), 1))
    salient = np.arange(len(faces)) % 2 == 0
    image = field_picture(vertices, faces, directions, salient, size=200)
    pixels = image.reshape(-1, 3).astype(int)
    assert np.any(pixels.max(axis=1) < 60)  # crosses in dark ink
    assert np.any((pixels[:, 2] > pixels[:, 1] + 20) & (pixels[:, 0] > pixels[:, 1]))  # purple


def test_volume_chart_draws_a_falling_line(design):
    image = volume_chart(design.volume_history)
    red = (image[:, :, 0] > 150) & (image[:, :, 1] < 100)
    rows, columns = np.nonzero(red)
    assert red.sum() > 100
    left, right = columns.min(), columns.max()
    assert rows[columns <= left + 2].mean() < rows[columns >= right - 2].mean()  # starts high, ends low


def test_write_design_plots(tmp_path, design):
    paths = write_design_plots(tmp_path, "shelf", design)
    assert [path.name for path in paths] == ["shelf_design.png", "shelf_volume.png"]
    assert all(path.read_bytes().startswith(b"\x89PNG") for path in paths)


def test_bitmap_text():
    mask = text_mask("1.5e-3", scale=1)
    assert mask.shape == (7, text_width("1.5e-3", scale=1))
    assert mask.any()
    with pytest.raises(ValueError, match="glyph"):
        text_mask("Q")
