"""Pictures a person reads, checked by content: the pour direction is the image's up, the
legend's swatches show the classes' colours, scale bars measure the part, colour bars name mm."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from matplotlib.image import imread
from scipy import ndimage

from kernel.casting.analysis.castability import CastState
from kernel.casting.analysis.report import SIDE_COLOURS, VIOLATION_COLOUR, removability_colours, write_pictures
from kernel.casting.mold.box import build_mold
from kernel.casting.mold.file_names import mold_files
from kernel.casting.mold.output import write_mold
from kernel.casting.pictures import (
    CASTABLE_COLOUR,
    DIRECTION_COLOURS,
    DISPLACEMENT_COLOUR_MAP,
    MOLD_COLOURS,
    NOT_CASTABLE_COLOUR,
    cast_panels,
    displacement_face_colours,
    displacement_figure,
    gauss_sphere_figure,
    mold_figure,
    mold_panel,
    removability_figure,
)
from kernel.pictures.legends import COLOUR_BAR_LABEL, SCALE_BAR_LABEL, ColourBar, colour_map_colours, save_png, scale_length


def _classify(image: np.ndarray, colours: dict) -> np.ndarray:
    """(h, w) object: the name of the colour each pixel is a shade of (within 3 degrees of hue), or None."""
    pixels = image.reshape(-1, 3).astype(np.float64)
    names = list(colours)
    directions = np.array([colours[name] for name in names], dtype=np.float64)
    cosines = (pixels / np.maximum(np.linalg.norm(pixels, axis=1), 1e-9)[:, None]) @ (directions / np.linalg.norm(directions, axis=1)[:, None]).T
    best = np.argmax(cosines, axis=1)
    found = np.array(names, dtype=object)[best]
    found[(cosines.max(axis=1) < np.cos(np.radians(3.0))) | (pixels.max(axis=1) >= 254)] = None
    return found.reshape(image.shape[:2])


def _legend_swatches(figure, path) -> dict[str, np.ndarray]:
    """Label -> RGB (0..1) read from the saved PNG at the centre of each legend swatch."""
    picture = imread(path)[:, :, :3]
    legend = figure.legends[0]
    renderer = figure.canvas.get_renderer()
    swatches = {}
    for handle, text in zip(legend.legend_handles, legend.get_texts()):
        if hasattr(handle, "get_facecolor") and not hasattr(handle, "get_xdata"):
            box = handle.get_window_extent(renderer)
            swatches[text.get_text()] = picture[int(round(picture.shape[0] - (box.y0 + box.y1) / 2)), int(round((box.x0 + box.x1) / 2))]
    return swatches


def _two_box_state() -> CastState:
    """A 10 x 10 x 30 mm box on side 1 (x > 0) and a 10 x 10 x 10 mm box on side 2 stacked above it along z."""
    low = trimesh.creation.box(bounds=[[1.0, -5.0, 0.0], [11.0, 5.0, 30.0]])
    high = trimesh.creation.box(bounds=[[-11.0, -5.0, 30.0], [-1.0, 5.0, 40.0]])
    both = trimesh.util.concatenate([low, high])
    return CastState(both.vertices, both.faces, (1.0, 0.0, 0.0), 0.0, (1.0, 0.0, 0.0), (-1.0, 0.0, 0.0))


def _rows(mask: np.ndarray) -> np.ndarray:
    return np.nonzero(mask)[0]


def test_scale_lengths_are_round_and_fit():
    assert [scale_length(span) for span in (7.3, 10.0, 0.031, 1999.0, 2.0)] == [5.0, 10.0, 0.02, 1000.0, 2.0]
    with pytest.raises(ValueError, match="span_mm"):
        scale_length(0.0)


def test_a_colour_bar_needs_a_range():
    with pytest.raises(ValueError, match="low < high"):
        ColourBar(DISPLACEMENT_COLOUR_MAP, 1.0, 1.0, "displacement (mm)")


def test_the_pour_direction_is_the_image_up_and_the_plane_a_vertical_line():
    state = _two_box_state()  # the plane x = 0 is vertical: the pour direction is +z
    for panel in cast_panels(state, removability_colours(state)):
        found = _classify(panel.image, {"side 1": SIDE_COLOURS[1], "side 2": SIDE_COLOURS[2]})
        top_box, bottom_box = _rows(found == "side 2"), _rows(found == "side 1")
        assert len(top_box) and len(bottom_box)
        assert top_box.max() < bottom_box.min() + 2  # the box at z 30..40 above the one at z 0..30
        assert top_box.min() == pytest.approx(panel.view.pixels(np.array([[0, 0, 40.0]]))[0, 1], abs=1.5)
        # the plane's trace: a vertical line at the column of x = 0, between the two boxes' columns
        trace = panel.view.pixels(panel.traces[0].points)
        assert trace[0, 0] == pytest.approx(trace[1, 0]) and abs(trace[0, 1] - trace[1, 1]) == pytest.approx(40 * panel.view.pixels_per_mm)
        columns_1, columns_2 = np.nonzero(found == "side 1")[1], np.nonzero(found == "side 2")[1]
        assert (columns_1.min() > trace[0, 0]) != (columns_2.min() > trace[0, 0])


def test_the_removability_legend_shows_the_class_colours_and_the_scale_bar_measures_the_part(tmp_path):
    state = _two_box_state()
    figure = removability_figure(state)
    path = save_png(figure, tmp_path / "removability.png")
    swatches = _legend_swatches(figure, path)
    expected = {"side 1 (half_1): removable along d1": SIDE_COLOURS[1], "side 2 (half_2): removable along d2": SIDE_COLOURS[2],
                "cut by the plane, removable": SIDE_COLOURS[0], "violating: not removable": VIOLATION_COLOUR}
    assert set(swatches) == set(expected)
    for label, colour in expected.items():
        assert swatches[label] == pytest.approx(colour, abs=1.5 / 255), label
    assert "parting plane" in [text.get_text() for text in figure.legends[0].get_texts()]
    # in the PNG, the panels are drawn pixel for pixel with the pour direction (+z) up
    picture = np.round(imread(path)[:, :, :3] * 255)
    renderer = figure.canvas.get_renderer()
    for ax in [ax for ax in figure.axes if ax.get_images()]:
        box = ax.get_window_extent(renderer)
        crop = picture[int(round(picture.shape[0] - box.y1)):int(round(picture.shape[0] - box.y0)), int(round(box.x0)):int(round(box.x1))]
        assert crop.shape[:2] == (500, 600)
        top = _rows((np.abs(crop - np.round(np.array(SIDE_COLOURS[2]) * 255)) <= 1).all(axis=2))
        bottom = _rows((np.abs(crop - np.round(np.array(SIDE_COLOURS[1]) * 255)) <= 1).all(axis=2))
        assert len(top) > 100 and len(bottom) > 100 and top.max() < bottom.min() + 2
    panels = cast_panels(state, removability_colours(state))
    for ax, panel in zip([ax for ax in figure.axes if ax.get_images()], panels):
        assert (ax.get_images()[0].get_array() == panel.image).all() and ax.yaxis_inverted()  # row 0 on top
        bar = [patch for patch in ax.patches if patch.get_label() == SCALE_BAR_LABEL][0]
        written = [text.get_text() for text in ax.texts if text.get_text().endswith(" mm")]
        assert written == [f"{bar.get_width() / panel.view.pixels_per_mm:g} mm"]
        # the part's 40 mm height along the pour direction covers 40 mm worth of pixels
        covered = _rows((panel.image < 250).any(axis=2))
        assert covered.max() - covered.min() + 1 == pytest.approx(40 * panel.view.pixels_per_mm, abs=2)


def test_the_gauss_sphere_marks_d1_upwards_seen_from_above_and_its_legend_matches(tmp_path):
    figure = gauss_sphere_figure(np.array([[0, 0, 1.0], [1.0, 0, 0]]), np.array([True, False]), (0.0, 0.6, 0.8), (0.0, -0.6, -0.8))
    path = save_png(figure, tmp_path / "sphere.png")
    swatches = _legend_swatches(figure, path)
    for label, colour in (("castable direction", CASTABLE_COLOUR), ("not castable", NOT_CASTABLE_COLOUR),
                          ("d1", DIRECTION_COLOURS[1]), ("d2", DIRECTION_COLOURS[2])):
        assert swatches[label] == pytest.approx(colour, abs=1.5 / 255), label
    from_above = figure.axes[0].get_images()[0].get_array()
    rows = _rows(_classify(np.asarray(from_above), {"d1": DIRECTION_COLOURS[1]}) == "d1")
    assert len(rows) and rows.max() < from_above.shape[0] / 2  # +y is up


def test_the_displacement_colour_bar_is_in_mm_and_matches_the_faces(tmp_path):
    state = _two_box_state()
    displacement = 0.05 * state.vertices[:, 2]  # 0 at the bottom, 2 mm at the top
    figure = displacement_figure(state, displacement)
    bars = [ax for ax in figure.axes if ax.get_label() == COLOUR_BAR_LABEL]
    assert len(bars) == 1 and "(mm)" in bars[0].get_ylabel()
    assert bars[0].get_ylim() == pytest.approx((0.0, 2.0))
    colours = displacement_face_colours(displacement, state.faces, 2.0)
    moved = displacement[state.faces].mean(axis=1)
    assert colours == pytest.approx(colour_map_colours(DISPLACEMENT_COLOUR_MAP, moved, 0.0, 2.0))
    path = save_png(figure, tmp_path / "displacement.png")
    width, height = figure.get_size_inches() * figure.dpi
    assert imread(path).shape[:2] == (round(height), round(width))


@pytest.fixture(scope="module")
def sphere_mold():
    """A sphere of radius 10 mm cut at its equator, poured along (1, 1, 0)."""
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=10.0)
    state = CastState(sphere.vertices, sphere.faces, (0, 0, 1), 0.0, (0, 0, 1), (0, 0, -1))
    return build_mold(state, up=(1.0, 1.0, 0.0))


def test_mold_halves_show_sockets_on_half_1_and_bumps_on_half_2_and_the_spout_at_the_top(sphere_mold):
    for half, kind, other in ((1, "socket", "bump"), (2, "bump", "socket")):
        panel, kinds = mold_panel(sphere_mold, half, f"half_{half}")
        assert kind in kinds and other not in kinds
        found = _classify(panel.image, MOLD_COLOURS)
        assert ndimage.label(found == kind)[1] == len(sphere_mold.keys) > 0
        assert not (found == other).any()
        block = _rows((found == "parting") | (found == "cavity"))
        spout = _rows(found == "cavity")
        share = (spout - block.min()) / (block.max() - block.min())
        assert share.min() == pytest.approx(0.0, abs=0.01) and share.max() < 0.8  # the spout leaves through the top, nothing at the bottom


def test_the_mold_picture_names_the_half_files_and_its_legend_the_kinds(sphere_mold, tmp_path):
    figure = mold_figure(sphere_mold, [["a_half_1.stl"], ["a_half_2.stl"]])
    path = save_png(figure, tmp_path / "mold.png")
    titles = [ax.get_title() for ax in figure.axes if ax.get_images()]
    assert titles[0].startswith("half_1: a_half_1.stl") and titles[1].startswith("half_2: a_half_2.stl")
    swatches = _legend_swatches(figure, path)
    labels = {"key sockets (in half_1)": "socket", "key bumps (on half_2)": "bump", "parting face": "parting", "cavity and channels": "cavity"}
    for label, kind in labels.items():
        assert swatches[label] == pytest.approx(MOLD_COLOURS[kind], abs=1.5 / 255), label


def test_write_mold_titles_the_halves_with_the_files_it_writes(sphere_mold, tmp_path):
    written = write_mold(sphere_mold, tmp_path, "ball", {})
    picture = tmp_path / "ball_mold.png"
    assert picture in written and written == mold_files(tmp_path, "ball")
    assert imread(picture).shape[2] in (3, 4)


def test_write_pictures_writes_both_figures(tmp_path):
    state = _two_box_state()
    report = {"tested_directions": [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], "tested_castable": [True, False]}
    paths = write_pictures(state, report, tmp_path / "box")
    assert [path.name for path in paths] == ["box_removability.png", "box_gauss_sphere.png"]
    assert all(imread(path).shape[0] > 400 for path in paths)
