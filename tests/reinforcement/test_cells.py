"""Tests of the local-global cell optimization (thesis 003 §3.7.1) on cell networks of the samples.

The networks here are the plate samples' own grids (:func:`kernel.samples.shells.grid_cell_network`):
valid cell networks, so these tests don't depend on the field-aligned builder.
"""

from __future__ import annotations

import dataclasses
import numpy as np
import pytest

from kernel.samples import shells as shell_samples
from kernel.reinforcement.beams import beam_network, beam_stiffness, block_stress, shell_stiffness, solve_displacements
from kernel.reinforcement.cells import _traces, beam_edge_index, network_loads, network_supports, optimize_cells
from kernel.reinforcement.settings import CellSettings
from kernel.samples.shells import grid_cell_network


def _design(problem, **settings):
    return optimize_cells(problem, grid_cell_network(problem), CellSettings(**settings))


@pytest.fixture(scope="module")
def shelf_design():
    problem = shell_samples.shelf(resolution=0.5)
    messages = []
    design = optimize_cells(problem, grid_cell_network(problem), progress=lambda done, total, text: messages.append(text))
    return problem, design, messages


def _fill(design):
    return (design.width / design.beams.side_height).sum(axis=1)


def _independent_stress(problem, design):
    """(t, 3) MPa: the block stresses of the design from a global solve of its own."""
    material = problem.material
    stiffness = (beam_stiffness(design.beams, design.width, design.thickness, material.youngs_modulus)
                 + shell_stiffness(design.beams.vertices, design.beams.triangles, problem.shell_thickness,
                                   material.youngs_modulus))
    displacements = solve_displacements(stiffness, design.forces, design.supports)
    return block_stress(design.beams, displacements, design.thickness, material.youngs_modulus)


def test_shelf_design_holds_the_stress_bound(shelf_design):
    """Every block stress, from an independent global solve of the final design, is at most sigma_0 (1 + 1e-6)."""
    problem, design, _ = shelf_design
    material = problem.material
    stress = _independent_stress(problem, design)
    assert stress.max() <= material.allowed_stress * (1 + 1e-6)
    assert stress.max() >= 0.99 * material.allowed_stress  # the lightest design is critically stressed somewhere
    assert design.overloaded == 0
    assert np.all(_fill(design) <= 1 + 1e-9)
    assert np.all((design.thickness >= 0) & (design.thickness <= problem.max_thickness))
    assert np.all(design.width >= 0)


def test_shelf_volume_converges_within_20_iterations(shelf_design):
    problem, design, messages = shelf_design
    iterated = design.volume_history[:-1]
    assert len(iterated) <= 20
    assert abs(iterated[-1] - iterated[-2]) <= 1e-3 * iterated[-2]
    filled = problem.max_thickness * design.beams.area.sum()
    assert iterated[0] < filled and design.volume < 0.2 * filled
    assert design.volume >= iterated[-1]  # the repair adds more than thinning traces at the width floor removes
    chosen = [text for text in messages if text.startswith(f"{design.start} start: ")]
    assert len(chosen) == len(iterated) and "volume" in chosen[-1]


@pytest.mark.parametrize("sample", [shell_samples.shelf, shell_samples.cantilever_plate])
def test_loads_and_supports_move_onto_the_network(sample):
    problem = sample(resolution=0.25)
    network = grid_cell_network(problem)
    np.testing.assert_allclose(network_loads(problem, network).sum(axis=0), problem.free_loads.sum(axis=0), atol=1e-9)
    np.testing.assert_array_equal(network_supports(problem, network), problem.supports)


def test_raising_the_thickness_bound_turns_a_bending_plate_into_ribs():
    """Fig. 3.20: with a low h_max the shelf fills its cells (a thicker plate); a high one leaves narrow ribs.

    The fill is the mean over all cells, the share of the plate the blocks cover. (Over the cells with a block
    above half the bound it would count the ribs' own cells only: the plastic start gathers them into 100 of 576
    cells at h_max 8 mm, which they fill to 0.025 on average, against 0.006 over 528 cells from the uniform start.)
    """
    base = shell_samples.shelf(resolution=0.25)
    fills, volumes = [], []
    for largest in (1.0, 2.0, 4.0, 8.0):
        design = _design(dataclasses.replace(base, max_thickness=largest))
        assert design.overloaded == 0
        fills.append(_fill(design).mean())
        volumes.append(design.volume)
    assert np.all(np.diff(fills) < 0) and fills[0] > 0.2 and fills[-1] < 0.02
    assert np.all(np.diff(volumes) < 0)


def test_raising_the_minimum_thickness_makes_tall_beams_in_tension():
    """Fig. 3.21: an in-plane cantilever fills its cells thinly; a minimum thickness makes narrow, tall beams."""
    base = dataclasses.replace(shell_samples.cantilever_plate(resolution=0.25, in_plane=True, load=200.0),
                               shell_thickness=0.1)
    fills = []
    for smallest in (0.0, 1.0, 3.0):
        design = _design(dataclasses.replace(base, min_thickness=smallest))
        loaded = design.stress_ratio.max(axis=1) > 0.5
        fills.append(_fill(design)[loaded].mean())
        assert design.thickness[loaded].min() >= smallest - 1e-12
    assert np.all(np.diff(fills) < 0) and fills[0] > 0.8 and fills[-1] < 0.3


def test_zero_loads_give_an_empty_reinforcement():
    shelf = shell_samples.shelf(resolution=0.25)
    problem = dataclasses.replace(shelf, loads=np.zeros_like(shelf.vertices))
    design = _design(problem)
    assert design.volume == 0 and not np.any(design.width) and design.max_stress_ratio == 0


def test_supports_on_one_line_are_an_error_that_says_so():
    problem = shell_samples.shelf(resolution=0.25)
    one_end = np.flatnonzero(problem.vertices[:, 0] < 1e-9)
    with pytest.raises(ValueError, match="supports"):
        _design(dataclasses.replace(problem, supports=one_end))


def test_a_thickness_bound_too_low_for_the_load_is_reported():
    design = _design(dataclasses.replace(shell_samples.shelf(resolution=0.25), max_thickness=0.3))
    assert design.overloaded > 0 and design.max_stress_ratio > 1
    full = _fill(design)[np.any(design.stress_ratio > 1 + 1e-6, axis=1)]
    assert np.all(full > 1 - 1e-6)  # only cells already full at the largest thickness stay over


def test_settings_are_checked():
    for bad in (dict(iterations=0), dict(step=0.0), dict(step=1.5), dict(min_width=0.5)):
        with pytest.raises(ValueError):
            CellSettings(**bad)


def test_coherent_candidates_stay_within_the_slack_and_match_the_targets():
    from kernel.reinforcement.cell_local_step import solve_local_step
    from kernel.reinforcement.cells import _coherent_candidates

    rng = np.random.default_rng(5)
    cells = 200
    heights = rng.uniform(2.0, 6.0, (cells, 3))
    local = solve_local_step(rng.uniform(0, 5, (cells, 3)), rng.uniform(0, 5, (cells, 3)), heights,
                             heights[:, 0] * 4.0 / 2, 4.0)
    target = rng.uniform(0, 1.0, (cells, 3))
    width, thickness = _coherent_candidates(local, target, 0.1)
    best_width, _ = _coherent_candidates(local, target, 0.0)
    np.testing.assert_array_equal(best_width, local.width)
    chosen = np.array([[np.allclose(width[c], local.candidate_width[c, k]) and
                        np.allclose(thickness[c], local.candidate_thickness[c, k]) for k in range(local.candidate_width.shape[1])]
                       for c in range(cells)])
    assert np.all(chosen.any(axis=1))
    picked = np.argmax(chosen, axis=1)
    assert np.all(local.candidate_volume[np.arange(cells), picked] <= 1.1 * local.candidate_volume[:, 0] + 1e-12)
    assert np.all(np.abs(width - target).sum(axis=1) <= np.abs(local.width - target).sum(axis=1) + 1e-12)


def test_a_design_with_stream_coherence_holds_the_bound():
    from kernel.reinforcement.cross_field import stress_cross_field
    from kernel.reinforcement.network.build import build_cell_network

    problem = shell_samples.bowl(resolution=0.3)
    field = stress_cross_field(problem.vertices, problem.faces, problem.supports, problem.free_loads,
                               problem.max_thickness / 2, problem.material.strain_bound)
    network = build_cell_network(problem.vertices, problem.faces, field.directions, problem.cell_size)
    design = optimize_cells(problem, network, CellSettings(stream_coherence=0.05))
    assert design.overloaded == 0 and design.max_stress_ratio <= 1 + 1e-6


def test_the_plastic_start_gathers_the_bending_cantilever_into_lighter_ribs():
    """benchmarks/shell_slsqp.py's cantilever across its plane (396 blocks): with the plastic start the final
    design holds the bound at about 0.6 of the volume reached from the uniform start alone (measured 1138
    against 1910 mm^3), with the two blocks of every cell diagonal at one thickness."""
    problem = shell_samples.cantilever_plate(resolution=0.0784, in_plane=False, load=10.0)
    network = grid_cell_network(problem)
    plastic = optimize_cells(problem, network, CellSettings(iterations=60))
    uniform = optimize_cells(problem, network, CellSettings(iterations=60, plastic_start=False))
    for design in (plastic, uniform):
        assert design.overloaded == 0
        assert _independent_stress(problem, design).max() <= problem.material.allowed_stress * (1 + 1e-6)
    assert plastic.volume < 0.7 * uniform.volume
    assert (plastic.start, uniform.start) == ("plastic", "uniform")
    beams = plastic.beams
    diagonal = np.zeros(len(beams.edges), dtype=bool)
    diagonal[beam_edge_index(beams, network.edges[network.is_diagonal])] = True
    on_diagonal = diagonal[beams.block_edge]
    thickest, thinnest = np.zeros(len(beams.edges)), np.full(len(beams.edges), np.inf)
    np.maximum.at(thickest, beams.block_edge[on_diagonal], plastic.thickness[on_diagonal])
    np.minimum.at(thinnest, beams.block_edge[on_diagonal], plastic.thickness[on_diagonal])
    np.testing.assert_array_equal(thickest[diagonal], thinnest[diagonal])


def test_traces_are_the_floor_blocks_within_the_bound_at_the_lowest_thickness():
    """_traces: a block at the width floor is a trace exactly when its stress (3.6), at the same displacements and
    the lowest thickness, is within the bound; blocks off the floor never are."""
    network = grid_cell_network(shell_samples.shelf(resolution=0.1))
    beams = beam_network(network.vertices, network.triangles)
    rng = np.random.default_rng(3)
    displacements = rng.normal(size=beams.vertices.shape) * [0.03, 0.03, 0.2]  # mm: some blocks over the bound even thin
    at_floor = rng.random(beams.block_edge.shape) < 0.5
    youngs_modulus, allowed, lowest = 3500.0, 40.0, 0.2
    trace = _traces(beams, displacements, at_floor, lowest, youngs_modulus, allowed)
    stress = block_stress(beams, displacements, np.full(beams.block_edge.shape, lowest), youngs_modulus)
    assert np.any(trace) and not np.any(trace & ~at_floor)
    assert np.all(stress[trace] <= allowed)
    left = at_floor & ~trace
    assert np.any(left) and np.all(stress[left] > allowed)
