"""The rib-reinforcement capability end to end through its façade, :mod:`kernel.shell_ribs`: a coarse shelf
reinforced, its B-rep and mesh solids valid, closed and of one volume, written and read back."""

from __future__ import annotations

import json

import build123d as bd
import numpy as np
import pytest
import trimesh

import kernel.shell_ribs as shell_ribs
from kernel.shell_ribs import CellSettings, reinforce, rib_solid_brep, rib_solid_mesh, shelf, write_reinforcement

LENGTH, WIDTH, SHELL = 80.0, 38.0, 0.5
"""mm: the shelf of :func:`kernel.shell_ribs.shelf`, its size and shell thickness."""
SAME_SOLID = 1e-2
"""Relative agreement of the B-rep's and the mesh's volumes: the same sections on a flat shell; the mesh
trims what hangs over the boundary, the B-rep moves the end caps onto the wall (under 1e-4 mm^3 per end)."""


@pytest.fixture(scope="module")
def result():
    """A coarse shelf (12 mm cells, a few iterations): reinforced in under a second, its B-rep in a few."""
    return reinforce(shelf(resolution=0.3, cell_size=12.0), CellSettings(iterations=5))


@pytest.fixture(scope="module")
def solids(result):
    arguments = (result.problem, result.network, result.design)
    return rib_solid_brep(*arguments), rib_solid_mesh(*arguments)


def test_the_facade_names_what_it_exports():
    assert len(set(shell_ribs.__all__)) == len(shell_ribs.__all__)
    assert all(hasattr(shell_ribs, name) for name in shell_ribs.__all__)


def test_reinforce_holds_the_stress_bound_with_ribs(result):
    design = result.design
    assert design.volume > 0
    assert design.max_stress_ratio <= 1 + 1e-6
    assert len(result.network.cell_sizes) > 0 and set(result.seconds) == {"field", "network", "cells"}


def test_brep_is_one_valid_solid_over_the_plain_shell(solids):
    brep, _ = solids
    assert brep.solid.is_valid and len(brep.solid.solids()) == 1
    assert brep.shell_volume == pytest.approx(LENGTH * WIDTH * SHELL, rel=1e-9)
    assert brep.rib_volume > 0 and brep.volume == pytest.approx(brep.shell_volume + brep.rib_volume)


def test_mesh_is_one_closed_body_of_the_breps_volume(solids):
    brep, mesh = solids
    surface = mesh.as_trimesh()
    assert surface.is_watertight and surface.is_winding_consistent and surface.is_volume and mesh.bodies == 1
    assert surface.volume == pytest.approx(mesh.volume, rel=1e-9)
    assert mesh.shell_volume == pytest.approx(brep.shell_volume, rel=1e-9)
    assert mesh.volume == pytest.approx(brep.volume, rel=SAME_SOLID)
    assert mesh.rib_volume == pytest.approx(brep.rib_volume, rel=SAME_SOLID)


def test_written_solids_read_back(result, solids, tmp_path):
    brep, mesh = solids
    outputs = [tmp_path / "shelf.step", tmp_path / "shelf.stl", tmp_path / "shelf.3mf"]
    written, report = write_reinforcement(result, outputs, min_feature=0.0)
    assert set(shell_ribs.reinforcement_files(outputs)) == set(written)
    assert all(path.is_file() and path.stat().st_size > 0 for path in written)
    step = bd.import_step(str(outputs[0]))
    assert step.is_valid and step.volume == pytest.approx(brep.volume, rel=1e-6)
    for path in outputs[1:]:
        read = trimesh.load(path, force="mesh")
        assert read.volume == pytest.approx(mesh.volume, rel=1e-6)
        assert np.ptp(read.bounds[:, :2], axis=0) == pytest.approx([LENGTH, WIDTH], abs=1e-6)
    saved = json.loads((tmp_path / "shelf_report.json").read_text())
    assert saved == json.loads(json.dumps(report))
    assert saved["brep_volume_mm3"] == pytest.approx(brep.volume) and saved["mesh_volume_mm3"] == pytest.approx(mesh.volume)
