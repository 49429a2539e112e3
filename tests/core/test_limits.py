"""Limits on the work a request may ask for: each refusal names the parameter, the value and the limit."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from kernel.core.limits import (
    MAXIMUM_CASTABLE_FACES,
    MAXIMUM_MOLD_FACES,
    MAXIMUM_PART_SIZE_MM,
    MINIMUM_PART_SIZE_MM,
    check_castable_faces,
    check_count,
    check_length,
    check_mold_faces,
    check_part_size,
    likely_scales,
    part_size,
    size_text,
    unit_warning,
)
from kernel.core.parameters import ParameterError


@pytest.mark.parametrize("value, expected", [(0, 0), (7, 7), (np.int64(7), 7), (np.uint16(64), 64)])
def test_counts_in_range_come_back_as_ints(value, expected):
    count = check_count("keys", value, 64)
    assert count == expected and type(count) is int


@pytest.mark.parametrize("value, rule", [(-1, "0..64"), (65, "0..64"), (10**400, "0..64"), (2.0, "whole number"),
                                         (True, "whole number"), (np.bool_(False), "whole number"), ("3", "whole number")])
def test_counts_out_of_range_or_not_whole_are_refused(value, rule):
    with pytest.raises(ParameterError, match=rule) as caught:
        check_count("keys", value, 64, advice="use fewer")
    assert caught.value.name == "keys"


def test_count_advice_follows_the_range():
    with pytest.raises(ParameterError, match=r"keys = 100: must be a whole number in 1\.\.64; use fewer"):
        check_count("keys", 100, 64, 1, advice="use fewer")


@pytest.mark.parametrize("value", [1e-3, 5, MAXIMUM_PART_SIZE_MM, np.float32(2.5)])
def test_lengths_within_the_part_limit_are_accepted(value):
    assert check_length("radius", value) == pytest.approx(float(value))


@pytest.mark.parametrize("value, rule", [(MAXIMUM_PART_SIZE_MM * 1.001, "MAXIMUM_PART_SIZE_MM"), (10**400, "finite"),
                                         (math.inf, "finite"), (0.0, "> 0"), (-1.0, "> 0")])
def test_lengths_beyond_the_limit_or_not_positive_are_refused(value, rule):
    with pytest.raises(ParameterError, match=rule) as caught:
        check_length("radius", value)
    assert caught.value.name == "radius"


def test_a_length_limit_names_its_own_constant():
    with pytest.raises(ParameterError, match=r"wall = 300: must be <= 200 mm \(kernel.core.limits.MAXIMUM_WALL_MM"):
        check_length("wall", 300, 200.0, "MAXIMUM_WALL_MM", "the thickest mold wall")


def _cube(size: float) -> np.ndarray:
    return size * np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)


@pytest.mark.parametrize("size", [MINIMUM_PART_SIZE_MM, 20.0, MAXIMUM_PART_SIZE_MM])
def test_parts_between_the_limits_pass_with_their_size(size):
    assert check_part_size(_cube(size)) == pytest.approx(size) == part_size(_cube(size))


@pytest.mark.parametrize("size, words", [(2 * MAXIMUM_PART_SIZE_MM, "beyond the largest part"),
                                         (1e6, "beyond the largest part"), (MINIMUM_PART_SIZE_MM / 2, "below the smallest"),
                                         (0.0, "below the smallest"), (math.nan, "beyond the largest part")])
def test_parts_outside_the_limits_are_refused_naming_the_caller_parameter(size, words):
    with pytest.raises(ParameterError, match=words) as caught:
        check_part_size(_cube(size), "scale", 1e9, "use --scale")
    assert caught.value.name == "scale" and caught.value.value == 1e9
    assert str(caught.value).endswith("use --scale")


@pytest.mark.parametrize("faces, cavities", [(MAXIMUM_MOLD_FACES, 1), (MAXIMUM_MOLD_FACES // 4, 4), (1, 64)])
def test_mold_face_counts_up_to_the_limit_pass(faces, cavities):
    check_mold_faces(faces, cavities)


@pytest.mark.parametrize("faces, cavities", [(MAXIMUM_MOLD_FACES + 1, 1), (1_310_720, 1), (MAXIMUM_MOLD_FACES // 4 + 1, 4)])
def test_mold_face_counts_beyond_the_limit_advise_decimation(faces, cavities):
    with pytest.raises(ParameterError, match="decimate the mesh to at most") as caught:
        check_mold_faces(faces, cavities)
    assert caught.value.name == "faces" and f"{MAXIMUM_MOLD_FACES // cavities:,} faces" in str(caught.value)


def test_castable_face_counts_beyond_the_limit_advise_decimation():
    check_castable_faces(MAXIMUM_CASTABLE_FACES)
    with pytest.raises(ParameterError, match="decimate the mesh to at most 200,000 faces") as caught:
        check_castable_faces(MAXIMUM_CASTABLE_FACES + 1)
    assert caught.value.name == "faces"


def test_a_deformation_beyond_the_face_limit_is_refused_before_any_stage():
    from kernel.casting.deformation.job import deform_to_castable

    grid = trimesh.creation.icosphere(subdivisions=7)  # 327,680 faces
    stages = []
    with pytest.raises(ParameterError, match="MAXIMUM_CASTABLE_FACES"):
        deform_to_castable(grid.vertices * 20.0, grid.faces, progress=lambda *stage: stages.append(stage))
    assert stages == []


@pytest.mark.parametrize("size, factors, fits", [(1.5, [10.0, 25.4], True), (0.3, [1000.0], True), (0.05, [1000.0], True),
                                                 (40000.0, [0.001], True), (4000.0, [0.001], False), (1e7, [0.001], False)])
def test_the_likely_scale_brings_the_part_to_a_usual_size(size, factors, fits):
    """Each suggested factor makes the part 10-500 mm; when none can (4 m, 10 km), the nearest one."""
    assert [factor for _, factor in likely_scales(size)] == factors
    assert all(10.0 <= size * factor <= 500.0 for factor in factors) == fits


@pytest.mark.parametrize("size, warned", [(1.5, True), (4.99, True), (5.0, False), (300.0, False), (2000.0, False), (2500.0, True)])
def test_unusual_sizes_get_a_warning_naming_scale_and_the_size(size, warned):
    warning = unit_warning(size)
    assert (warning is not None) == warned
    if warned:
        assert f"the part is {size:.4g} mm across" in warning and "--scale" in warning


def test_a_part_beyond_the_limits_is_refused_with_the_likely_scale():
    with pytest.raises(ParameterError, match=r"--scale 0.001 \(a file in micrometres\)"):
        check_part_size(_cube(4000.0))
    with pytest.raises(ParameterError, match=r"--scale 1000 \(a file in metres\)"):
        check_part_size(_cube(0.05))


def test_the_size_in_words_is_the_bounding_box():
    assert size_text(_cube(1.5) * [1.0, 0.8, 0.6]) == "the part is 1.5 x 1.2 x 0.9 mm"
