"""Tests of where the ribs sit across the shell (:mod:`kernel.reinforcement.placement`): the tension share of a
flat plate's blocks is 1 under in-plane loads and 0 under loads across it (closed forms: on a flat
network in-plane displacements bend no edge and out-of-plane ones stretch none, to first order),
and "auto" centres the ribs only where they work in tension on a shell."""

from __future__ import annotations

from dataclasses import replace

import pytest

from kernel.samples import shells as shell_samples
from kernel.reinforcement.mesh import rib_solid_mesh
from kernel.reinforcement.placement import rib_placement, tension_share
from kernel.reinforcement.pipeline import reinforce


@pytest.fixture(scope="module", params=[True, False], ids=["in-plane", "across"])
def plate(request):
    problem = shell_samples.cantilever_plate(resolution=0.25, in_plane=request.param)
    result = reinforce(problem)
    return request.param, problem, result


def test_flat_plate_in_its_plane_is_all_tension_and_across_it_all_bending(plate):
    in_plane, _, result = plate
    assert tension_share(result.design) == pytest.approx(1.0 if in_plane else 0.0, abs=1e-9)


def test_auto_centres_the_ribs_that_work_in_tension_on_a_shell(plate):
    in_plane, problem, result = plate
    assert rib_placement(result.design, problem.shell_thickness) == ("centered" if in_plane else "standing")
    assert rib_placement(result.design, 0.0) == "standing"  # nothing to centre on
    assert rib_placement(result.design, problem.shell_thickness, "standing") == "standing"


def test_auto_placement_reaches_the_solid(plate):
    in_plane, problem, result = plate
    mesh = rib_solid_mesh(problem, result.network, result.design, min_feature=0.8)
    assert mesh.streams and all(rib.centered == in_plane for rib in mesh.streams)
    tallest = max(float(rib.thickness.max()) for rib in mesh.streams)
    expected = -tallest / 2 if in_plane else 0.0  # the slab's back face
    assert mesh.manifold.bounding_box()[2] == pytest.approx(expected, abs=1e-6)


def test_unknown_placement_is_an_error(plate):
    _, problem, result = plate
    with pytest.raises(ValueError, match="placement"):
        rib_placement(result.design, problem.shell_thickness, "below")


def test_unloaded_design_counts_as_bending(plate):
    _, problem, _ = plate
    result = reinforce(replace(problem, loads=0 * problem.loads))
    assert tension_share(result.design) == 0.0


def test_centred_ribs_on_a_curved_shell_make_one_body_and_one_valid_solid():
    """A hemisphere with a 0.5 mm shell under 300 times the bowl's load (a membrane: tension share > 0.5):
    auto centres its ribs, the mesh is one watertight body and the B-rep one valid solid within 1 % of it."""
    from kernel.reinforcement.brep import rib_solid_brep  # noqa: PLC0415 - OCCT, only here in this module

    problem = shell_samples.bowl(resolution=0.3)
    problem = replace(problem, shell_thickness=0.5, loads=300 * problem.loads)
    result = reinforce(problem)
    assert rib_placement(result.design, problem.shell_thickness) == "centered"
    mesh = rib_solid_mesh(problem, result.network, result.design, min_feature=0.8)
    brep = rib_solid_brep(problem, result.network, result.design, min_feature=0.8)
    assert mesh.bodies == 1 and mesh.rib_volume > 0.1 * mesh.volume
    assert all(rib.centered for rib in mesh.streams + brep.streams)
    assert len(brep.solid.solids()) == 1 and brep.solid.is_valid
    assert brep.volume == pytest.approx(mesh.volume, rel=0.01)
