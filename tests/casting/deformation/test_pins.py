"""Pins: the ray-midpoint rule in closed form, suggestions inside the thick parts."""

from __future__ import annotations

import manifold3d
import numpy as np
import pytest
import trimesh

from kernel.casting.deformation.pins import ray_midpoint, suggested_pins
from kernel.mesh.manifold import to_manifold
from kernel.samples.figurine import figurine


@pytest.mark.parametrize("offset", [0.0, 3.0, 7.5])
def test_ray_midpoint_is_the_chord_midpoint(offset):
    sphere = manifold3d.Manifold.sphere(10.0, 256)
    midpoint = ray_midpoint(sphere, (offset, 0.0, 50.0), (0.0, 0.0, -1.0), 100.0)
    assert midpoint == pytest.approx([offset, 0.0, 0.0], abs=1e-2)
    assert ray_midpoint(sphere, (20.0, 0.0, 50.0), (0.0, 0.0, -1.0), 100.0) is None


def test_suggested_pins_lie_inside_the_thick_parts():
    vertices, faces = figurine(segments=32)
    solid = to_manifold(vertices, faces, "figurine")
    pins = suggested_pins(vertices, faces, count=4)
    assert 1 <= len(pins) <= 4
    for pin in pins:
        probe = manifold3d.Manifold.cube((0.2, 0.2, 0.2), True).translate(tuple(pin))
        assert (probe ^ solid).volume() == pytest.approx(probe.volume(), rel=1e-9)  # inside
    body_centre = np.array([0.0, 0.0, 0.0])
    assert np.linalg.norm(pins[0][:2] - body_centre[:2]) < 15.0  # the largest ball is in the body


@pytest.mark.parametrize("count, words", [(-1, "0..32"), (100_000, "0..32"), (2.5, "whole number"), (True, "whole number")])
def test_suggestion_counts_outside_the_limit_are_refused(count, words):
    from kernel.casting.deformation.pins import check_suggestion_count
    from kernel.core.parameters import ParameterError

    with pytest.raises(ParameterError, match=words) as caught:
        check_suggestion_count(count, "suggest_pins")
    assert caught.value.name == "suggest_pins"
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=10.0)
    with pytest.raises(ParameterError, match=words):
        suggested_pins(sphere.vertices, sphere.faces, count=count)
