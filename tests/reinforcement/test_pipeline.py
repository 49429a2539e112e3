"""End-to-end tests of the rib layout (thesis 003 ch. 3, stages 1-3) on the samples."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from kernel.samples import shells as shell_samples
from kernel.reinforcement.beams import beam_stiffness, block_stress, shell_stiffness, solve_displacements
from kernel.reinforcement.pipeline import reinforce


def _independent_stress_ratio(problem, design):
    """Largest block stress over sigma_0 from a fresh global solve of the final design."""
    material = problem.material
    stiffness = (beam_stiffness(design.beams, design.width, design.thickness, material.youngs_modulus)
                 + shell_stiffness(design.beams.vertices, design.beams.triangles, problem.shell_thickness,
                                   material.youngs_modulus))
    displacements = solve_displacements(stiffness, design.forces, design.supports)
    stress = block_stress(design.beams, displacements, design.thickness, material.youngs_modulus)
    return stress.max() / material.allowed_stress


@pytest.fixture(scope="module")
def shelf():
    problem = shell_samples.shelf()
    messages = []
    return problem, reinforce(problem, progress=lambda done, total, message: messages.append((done, message))), messages


def test_shelf_pipeline_holds_the_bound_with_ribs_along_the_span(shelf):
    problem, result, messages = shelf
    design = result.design
    assert _independent_stress_ratio(problem, design) <= 1 + 1e-6
    assert design.overloaded == 0 and design.volume > 0
    # a shelf spanning x between its end supports carries its load by ribs along x
    vectors = design.beams.vertices[design.beams.edges[:, 1]] - design.beams.vertices[design.beams.edges[:, 0]]
    along_x = np.abs(vectors[:, 0]) / design.beams.edge_length > np.cos(np.radians(20))
    material = design.width * design.thickness * design.beams.edge_length[design.beams.block_edge]
    per_edge = np.bincount(design.beams.block_edge.ravel(), material.ravel(), len(design.beams.edges))
    assert per_edge[along_x].sum() > 0.8 * per_edge.sum()
    assert [done for done, _ in messages][0] == 1 and messages[-1][0] == 3
    assert set(result.seconds) == {"field", "network", "cells"}


def test_shelf_network_follows_the_field(shelf):
    """Interior non-diagonal edges run along the field's cross (x or y on the shelf) within a few degrees."""
    _, result, _ = shelf
    network = result.network
    vectors = network.vertices[network.edges[:, 1]] - network.vertices[network.edges[:, 0]]
    vectors /= np.linalg.norm(vectors, axis=1, keepdims=True)
    kept = ~network.is_diagonal & ~network.is_boundary
    off_axis = np.degrees(np.arcsin(np.minimum(np.abs(vectors[kept, 0]), np.abs(vectors[kept, 1]))))
    assert np.mean(off_axis < 3.0) > 0.9


@pytest.mark.parametrize("sample", [shell_samples.bowl, shell_samples.pipe, shell_samples.cantilever_plate])
def test_samples_run_to_a_design_that_holds(sample):
    problem = sample(resolution=0.3)
    result = reinforce(problem)
    assert result.design.overloaded == 0
    assert _independent_stress_ratio(problem, result.design) <= 1 + 1e-6
    assert 0 < result.design.volume < problem.max_thickness * result.design.beams.area.sum()


def test_zero_loads_give_an_empty_reinforcement():
    problem = shell_samples.shelf(resolution=0.25)
    result = reinforce(dataclasses.replace(problem, loads=np.zeros_like(problem.vertices)))
    assert result.design.volume == 0 and not np.any(result.design.width)


def test_supports_on_one_line_are_an_error():
    problem = shell_samples.shelf(resolution=0.25)
    with pytest.raises(ValueError, match="supports"):
        reinforce(dataclasses.replace(problem, supports=np.flatnonzero(problem.vertices[:, 0] < 1e-9)))
