"""Tests of the cell network's entry point: progress, settings, an immutable result (kernel.reinforcement.network.build)."""

from __future__ import annotations

import numpy as np
import pytest

from kernel.reinforcement.network.build import build_cell_network
from kernel.reinforcement.network.cell_network import NetworkSettings

from network_cases import plate


def test_progress_reports_every_stage():
    vertices, faces = plate(100.0, 40.0, 600)
    calls = []
    build_cell_network(vertices, faces, np.tile([1.0, 0.0, 0.0], (len(faces), 1)), 10.0,
                       progress=lambda done, total, message: calls.append((done, total, message)))
    assert len(calls) >= 4 and calls[-1][0] == calls[-1][1]
    assert all(0 <= done <= total for done, total, _ in calls)


@pytest.mark.parametrize(("name", "value", "rule"), [
    ("seed", 0.0, r"seed: 0.0 \(share of H\) must lie in \(0, 2\]"),
    ("stop", 0.9, "stop: 0.9 must be below seed"),
    ("merge", 0.6, "merge: 0.6 must be below stop"),
    ("straight_angle", 90.0, r"straight_angle: 90.0 degrees must lie in \(0, 90\)"),
    ("hub_sides", 3, "hub_sides: 3 must be at least 4"),
])
def test_bad_settings_are_refused(name, value, rule):
    with pytest.raises(ValueError, match=rule):
        NetworkSettings(**{name: value})


def test_network_is_immutable(network_case):
    _, _, _, network = network_case("plate")
    with pytest.raises(ValueError):
        network.vertices[0, 0] = 1.0
    with pytest.raises(ValueError):
        network.streams[0][0] = 1
