"""Tests of the rib sections shared by the mesh and the B-rep solid (thesis 003 §3.7 "Inflation"):
the rectangle of a straight rib, its height standing or centred, the miter at a turn, the clamp and
the diagonals that split a part's sides."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kernel.core.errors import GeometryError
from kernel.reinforcement.sections import (
    RIB_SECTION_TOLERANCES,
    SIDE_SPLITS,
    RibSectionTolerances,
    rib_bottom,
    rib_sections,
    section_corners,
    split_counts,
    swept_sections,
    unflipped_scale,
)
from kernel.reinforcement.streams import RibStream

EXACT_ENDS = RibSectionTolerances(end_overlap=0.0)
"""Open ribs end exactly at their end points, for the closed forms."""


def flat_rib(points, width_left, width_right, thickness, centered=False) -> RibStream:
    """An open rib on the plane z = 0, normals +z, ``across`` to the left of its direction."""
    points = np.asarray(points, dtype=float)
    count = len(points)
    normals = np.tile([0.0, 0.0, 1.0], (count, 1))
    chords = np.diff(points, axis=0)
    chords /= np.linalg.norm(chords, axis=1, keepdims=True)
    across = np.cross(normals, np.vstack([chords[:1], chords]) + np.vstack([chords, chords[-1:]]))
    across /= np.linalg.norm(across, axis=1, keepdims=True)
    return RibStream(points, normals, across, np.full(count, float(thickness)), np.full(count, float(width_left)),
                     np.full(count, float(width_right)), np.arange(count - 1), centered=centered)


def corners_of(rib: RibStream, shell_thickness: float, tolerances: RibSectionTolerances = EXACT_ENDS) -> np.ndarray:
    """(K, 4, 3) section corners of ``rib`` on its own chords, as both solids compute them."""
    (_, sections, scale), = swept_sections([rib], None, shell_thickness, tolerances)
    return section_corners(sections, scale)


def test_straight_rib_sections_are_its_rectangle():
    """Widths left and right of the centre line, from ``shell_overlap`` below the shell's top to h_s + h."""
    rib = flat_rib([[0.0, 0, 0], [10, 0, 0]], 1.5, 0.5, 2.0)
    corners = corners_of(rib, 1.0)
    bottom = 1.0 - EXACT_ENDS.shell_overlap
    expected = np.array([[[0, -0.5, bottom], [0, 1.5, bottom], [0, 1.5, 3.0], [0, -0.5, 3.0]],
                         [[10, -0.5, bottom], [10, 1.5, bottom], [10, 1.5, 3.0], [10, -0.5, 3.0]]])
    assert corners == pytest.approx(expected, abs=1e-12)


def test_open_ends_reach_the_end_overlap_past_their_vertices():
    rib = flat_rib([[0.0, 0, 0], [10, 0, 0]], 1.0, 1.0, 2.0)
    corners = corners_of(rib, 0.5, RIB_SECTION_TOLERANCES)
    overlap = RIB_SECTION_TOLERANCES.end_overlap
    assert overlap > 0
    assert corners[0, :, 0] == pytest.approx(np.full(4, -overlap))
    assert corners[-1, :, 0] == pytest.approx(np.full(4, 10 + overlap))


@pytest.mark.parametrize(("shell_thickness", "bottom"), [(0.0, 0.0), (0.06, 0.03), (1.0, 0.95)])
def test_standing_ribs_start_at_most_half_the_shell_below_its_top(shell_thickness, bottom):
    assert rib_bottom(shell_thickness, RIB_SECTION_TOLERANCES) == pytest.approx(bottom)


def test_centred_rib_spans_the_shell_and_half_its_height_beyond_each_face():
    rib = flat_rib([[0.0, 0, 0], [10, 0, 0]], 1.0, 1.0, 3.0, centered=True)
    heights = corners_of(rib, 0.8)[..., 2]
    assert heights[:, :2] == pytest.approx(np.full((2, 2), -1.5))
    assert heights[:, 2:] == pytest.approx(np.full((2, 2), 0.8 + 1.5))


def test_sections_are_floored_at_the_smallest_section():
    rib = flat_rib([[0.0, 0, 0], [10, 0, 0]], 0.0, 0.0, 0.0)
    corners = corners_of(rib, 0.0)
    smallest = EXACT_ENDS.smallest_section
    assert np.ptp(corners[..., 1], axis=1) == pytest.approx(np.full(2, smallest))
    assert np.ptp(corners[..., 2], axis=1) == pytest.approx(np.full(2, smallest))


def test_turn_is_mitered_in_the_bisecting_plane():
    """At a 90 degree turn the section lies on the diagonal plane and is stretched by sqrt(2)."""
    rib = flat_rib([[0.0, 0, 0], [10, 0, 0], [10, 10, 0]], 1.0, 1.0, 2.0)
    sections = rib_sections(rib, np.ones(2, dtype=np.int64), None, (0.0, 0.0), EXACT_ENDS)
    assert sections.tangents[1] == pytest.approx(np.array([1.0, 1.0, 0.0]) / math.sqrt(2))
    assert np.linalg.norm(sections.lateral_left[1]) == pytest.approx(math.sqrt(2))
    assert np.linalg.norm(sections.vertical[1]) == pytest.approx(1.0)


def test_sharp_turn_is_clamped_on_its_inner_side_only():
    """A 120 degree turn of a rib 6 + 6 wide on 8 mm edges: the inner corners would pass the next part's plane."""
    turn = math.radians(120)
    rib = flat_rib([[-8.0, 0, 0], [0, 0, 0], [8 * math.cos(turn), 8 * math.sin(turn), 0]], 6.0, 6.0, 2.0)
    sections = rib_sections(rib, np.ones(2, dtype=np.int64), None, (0.0, 0.0), EXACT_ENDS)
    scale = unflipped_scale(sections, EXACT_ENDS, "rib")
    assert scale[1, 1] < 1  # the turn is to the left: the left side is the inner one
    assert np.all(scale[:, 0] == 1.0) and np.all(scale <= 1.0)


def test_section_turning_over_is_an_error():
    """A 10 mm tall rib bending up by 45 degrees after 1 mm: its top corners pass the part before."""
    rib = flat_rib([[5.0, 5, 0], [6, 5, 0], [7, 5, 1]], 0.5, 0.5, 10.0)
    with pytest.raises(GeometryError, match="rib 0 .* turns over"):
        list(swept_sections([rib], None, 0.0, EXACT_ENDS))


def test_thickness_changes_split_the_edges():
    rib = flat_rib([[0.0, 0, 0], [10, 0, 0]], 1.0, 1.0, 1.0)
    rib = RibStream(rib.points, rib.normals, rib.across, np.array([1.0, 2.0]), rib.width_left, rib.width_right, rib.edges)
    (counts,) = split_counts([rib], None, EXACT_ENDS)
    assert counts.tolist() == [math.ceil(math.log(2.0) / math.log1p(EXACT_ENDS.thickness_step))]


def test_opposite_sides_split_along_parallel_diagonals():
    """Side k of a part is the quad (start k, start k + 1, end k + 1, end k); its two triangles share one
    diagonal. Bottom and top run from the start's right to the end's left, left and right from the
    start's bottom to the end's top, so opposite sides stay apart where the normals twist."""
    def diagonal(side):
        first, second = SIDE_SPLITS[side]
        shared = sorted(set(first) & set(second))
        quad = [("start", side), ("start", (side + 1) % 4), ("end", (side + 1) % 4), ("end", side)]
        ends = dict(quad[position] for position in shared)
        return ends["start"], ends["end"]

    for side, (first, second) in enumerate(SIDE_SPLITS):
        assert sorted(set(first) | set(second)) == [0, 1, 2, 3]
        assert len(set(first) & set(second)) == 2
    right, left = (0, 3), (1, 2)  # corners: 0 bottom right, 1 bottom left, 2 top left, 3 top right
    bottom, top = (0, 1), (2, 3)
    for side in (0, 2):  # bottom, top
        start, end = diagonal(side)
        assert start in right and end in left
    for side in (1, 3):  # left, right
        start, end = diagonal(side)
        assert start in bottom and end in top


@pytest.mark.parametrize("changes, message", [(dict(shell_overlap=0.0), "shell_overlap"),
                                              (dict(rail_share=1.0), "rail_share"),
                                              (dict(end_overlap=-1.0), "end_overlap"),
                                              (dict(largest_miter=0.5), "largest_miter"),
                                              (dict(largest_split=0), "largest_split"),
                                              (dict(thickness_step=-0.1), "thickness_step")])
def test_bad_tolerances_are_errors(changes, message):
    with pytest.raises(ValueError, match=message):
        RibSectionTolerances(**changes)
