"""Tests of the per-cell local step (thesis 003 §3.4.1 (3.1)-(3.2), §3.7.1 (3.16)-(3.18), Prop. 1)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from kernel.reinforcement.cell_local_step import cell_volume, critical_widths, solve_local_step

GOLDEN_THRESHOLD = (3.0 - np.sqrt(5.0)) / 2.0
"""Width at h_max above which a lone bending block is lighter filled than thick:
(2 - y) sqrt(y) = 1 at sqrt(y) = (sqrt(5) - 1) / 2."""


def random_cells(rng: np.random.Generator, count: int) -> tuple[np.ndarray, np.ndarray]:
    """Heights (c, 3) mm and areas (c,) mm^2 of random triangles with angles above 15 degrees."""
    heights, areas = [], []
    while len(areas) < count:
        corners = rng.uniform(0.0, 10.0, size=(3, 2))
        sides = np.array([np.linalg.norm(corners[(i + 1) % 3] - corners[(i + 2) % 3]) for i in range(3)])
        edge_1, edge_2 = corners[1] - corners[0], corners[2] - corners[0]
        area = 0.5 * abs(edge_1[0] * edge_2[1] - edge_1[1] * edge_2[0])
        # Smallest angle from the law of sines: sin = 2 A / (product of the other two sides).
        sines = [2 * area / (sides[(i + 1) % 3] * sides[(i + 2) % 3]) for i in range(3)]
        if min(sines) > np.sin(np.radians(15)):
            heights.append(2 * area / sides)
            areas.append(area)
    return np.array(heights), np.array(areas)


def random_forces(rng: np.random.Generator, heights: np.ndarray, max_thickness: float, sigma0: float, scale: float):
    """Block forces (c, 3) of both kinds with zero entries, pure-tension and pure-bending cells.

    Scaled so that a block at ``max_thickness`` takes about ``scale`` of its cell's height.
    """
    count = len(heights)
    tension = rng.lognormal(0.0, 1.0, size=(count, 3)) * scale * sigma0 * heights * max_thickness
    bending = rng.lognormal(0.0, 1.0, size=(count, 3)) * scale * sigma0 * heights * max_thickness**2 / 6
    tension[rng.random((count, 3)) < 0.15] = 0.0
    bending[rng.random((count, 3)) < 0.15] = 0.0
    kind = rng.integers(0, 4, size=count)
    bending[kind == 0] = 0.0  # pure tension
    tension[kind == 1] = 0.0  # pure bending
    return tension, bending


def normalized_widths(tension, bending, heights, inverse_thickness, sigma0):
    """y = (g^t z + 6 g^b z^2) / (sigma0 a) (3.17), broadcasting z over leading axes."""
    return (tension * inverse_thickness + 6.0 * bending * inverse_thickness**2) / (sigma0 * heights)


def assert_satisfies_local_problem(tension, bending, heights, thickness, width, max_thickness, min_thickness, sigma0):
    """(3.16): every loaded block critical, unloaded ones of width 0, (3.2) and the bounds."""
    assert np.all(np.isfinite(thickness)) and np.all(np.isfinite(width))
    assert np.all(thickness > 0)
    assert np.all(thickness <= max_thickness * (1 + 1e-12))
    assert np.all(thickness >= min_thickness * (1 - 1e-12))
    assert np.all(width >= 0)
    assert np.all((width / heights).sum(axis=-1) <= 1 + 1e-9)
    loaded = (tension + bending) > 0
    stress = np.divide(tension / thickness + 6 * bending / thickness**2, width, out=np.zeros_like(width), where=loaded)
    np.testing.assert_allclose(stress[loaded], sigma0, rtol=1e-9)
    assert np.all(width[~loaded] == 0)


# --------------------------------------------------------------------------- the must-show


@pytest.mark.parametrize("min_thickness", [0.0, 0.35])
def test_enumerated_minimum_beats_dense_grid(min_thickness):
    rng = np.random.default_rng(3 if min_thickness else 4)
    max_thickness, sigma0, grid = 1.5, 30.0, 60
    heights, areas = random_cells(rng, 200)
    tension, bending = random_forces(rng, heights, max_thickness, sigma0, 0.08)
    step = solve_local_step(tension, bending, heights, areas, max_thickness, min_thickness, sigma0)
    assert step.feasible.sum() > 150
    assert_satisfies_local_problem(tension[step.feasible], bending[step.feasible], heights[step.feasible],
                                   step.thickness[step.feasible], step.width[step.feasible], max_thickness, min_thickness, sigma0)
    low = 1.0 / max_thickness
    high = 1.0 / min_thickness if min_thickness else np.inf
    for cell in np.flatnonzero(step.feasible):
        alpha = tension[cell] / (sigma0 * heights[cell])
        beta = 6 * bending[cell] / (sigma0 * heights[cell])
        axes = []
        for i in range(3):
            if alpha[i] + beta[i] == 0:
                axes.append(np.array([low]))
                continue
            alone = 2.0 / (alpha[i] + np.sqrt(alpha[i] ** 2 + 4 * beta[i]))  # y_i = 1 by itself
            axes.append(np.linspace(low, max(low, min(high, alone)), grid))
        z = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        y = z * (alpha + beta * z)
        inside = y.sum(axis=1) <= 1.0
        volumes = cell_volume(y[inside], 1.0 / z[inside], np.full(inside.sum(), areas[cell]))
        assert step.volume[cell] <= volumes.min() * (1 + 1e-9), cell


def test_enumerated_minimum_beats_dense_sampling_of_the_filled_face():
    """Case 2 of Prop. 1: no point of the filled surface (3.18), sampled densely, is lighter."""
    rng = np.random.default_rng(11)
    max_thickness, sigma0 = 2.0, 1.0
    heights, areas = random_cells(rng, 60)
    tension = rng.lognormal(0.0, 1.0, size=(60, 3)) * 0.06 * heights * max_thickness
    bending = rng.lognormal(0.0, 1.0, size=(60, 3)) * 0.06 * heights * max_thickness**2 / 6
    for min_thickness in (0.0, 0.4):
        step = solve_local_step(tension, bending, heights, areas, max_thickness, min_thickness, sigma0)
        lattice = 120
        i, j = np.meshgrid(np.arange(lattice + 1), np.arange(lattice + 1), indexing="ij")
        keep = i + j <= lattice
        y = np.stack([i[keep], j[keep], lattice - i[keep] - j[keep]], axis=1) / lattice
        for cell in np.flatnonzero(step.feasible):
            alpha = tension[cell] / heights[cell]
            beta = 6 * bending[cell] / heights[cell]
            z = 2 * y / (alpha + np.sqrt(alpha**2 + 4 * beta * y))
            on_face = np.all((z >= 1 / max_thickness) & (z * min_thickness <= 1) & (y > 0), axis=1)
            if not on_face.any():
                continue
            volumes = cell_volume(y[on_face], 1 / z[on_face], np.full(on_face.sum(), areas[cell]))
            assert step.volume[cell] <= volumes.min() * (1 + 1e-9), cell


# --------------------------------------------------------------------------- cell volume (3.1)


def test_filled_cell_of_equal_thickness_is_a_prism():
    rng = np.random.default_rng(0)
    y = rng.dirichlet(np.ones(3), size=50)
    thickness = np.repeat(rng.uniform(0.2, 3.0, size=(50, 1)), 3, axis=1)
    area = rng.uniform(1.0, 10.0, size=50)
    np.testing.assert_allclose(cell_volume(y, thickness, area), area * thickness[:, 0], rtol=1e-12)


def test_single_full_block_and_empty_cell():
    rng = np.random.default_rng(1)
    thickness = rng.uniform(0.1, 3.0, size=(20, 3))
    area = rng.uniform(1.0, 10.0, size=20)
    for side in range(3):
        y = np.zeros((20, 3))
        y[:, side] = 1.0
        np.testing.assert_allclose(cell_volume(y, thickness, area), area * thickness[:, side], rtol=1e-12)
    np.testing.assert_array_equal(cell_volume(np.zeros((20, 3)), thickness, area), 0.0)


def test_single_block_is_a_trapezoid():
    """A block of normalized width y cuts a similar triangle of area (1 - y)^2 A off the cell."""
    y = np.linspace(0, 1, 11)
    widths = np.stack([y, np.zeros_like(y), np.zeros_like(y)], axis=1)
    thickness = np.full((11, 3), 2.0)
    np.testing.assert_allclose(cell_volume(widths, thickness, np.full(11, 3.0)), 3.0 * (1 - (1 - y) ** 2) * 2.0, atol=1e-14)


def test_volume_is_the_largest_permuted_expression():
    rng = np.random.default_rng(2)
    y = rng.dirichlet(np.ones(4), size=200)[:, :3]
    thickness = rng.uniform(0.1, 3.0, size=(200, 3))
    area = rng.uniform(1.0, 10.0, size=200)
    permuted = []
    for i, j, k in itertools.permutations(range(3)):
        yi, yj, yk = y[:, i], y[:, j], y[:, k]
        hi, hj, hk = thickness[:, i], thickness[:, j], thickness[:, k]
        permuted.append(area * ((2 - yi) * yi * hi + (2 - 2 * yi - yj) * yj * hj + (2 - 2 * yi - 2 * yj - yk) * yk * hk))
    np.testing.assert_allclose(cell_volume(y, thickness, area), np.max(permuted, axis=0), rtol=1e-12)


def test_volume_is_the_union_of_the_extruded_blocks():
    """Midpoint quadrature of max_i h_i [distance to side i <= w_i] over the triangle."""
    rng = np.random.default_rng(5)
    lattice = 300
    i, j = np.meshgrid(np.arange(lattice), np.arange(lattice), indexing="ij")
    up, down = i + j <= lattice - 1, i + j <= lattice - 2
    # Centroids of the lattice^2 equal sub-triangles, in barycentric coordinates
    # (lambda_i = distance to side i over a_i).
    lam = np.concatenate([
        np.stack([i[up] + 1 / 3, j[up] + 1 / 3, lattice - i[up] - j[up] - 2 / 3], axis=1),
        np.stack([i[down] + 2 / 3, j[down] + 2 / 3, lattice - i[down] - j[down] - 4 / 3], axis=1),
    ]) / lattice
    assert len(lam) == lattice**2
    for _ in range(5):
        y = rng.dirichlet(np.ones(4))[:3]
        thickness = rng.uniform(0.5, 2.0, size=3)
        column = np.where(lam <= y, thickness, 0.0).max(axis=1)
        expected = 4.0 * column.mean()
        got = cell_volume(y[None], thickness[None], np.array([4.0]))[0]
        assert got == pytest.approx(expected, rel=1e-2)


def test_volume_follows_the_sides():
    rng = np.random.default_rng(6)
    y = rng.dirichlet(np.ones(4), size=30)[:, :3]
    thickness = rng.uniform(0.1, 3.0, size=(30, 3))
    area = rng.uniform(1.0, 10.0, size=30)
    reference = cell_volume(y, thickness, area)
    for order in itertools.permutations(range(3)):
        np.testing.assert_allclose(cell_volume(y[:, order], thickness[:, order], area), reference, rtol=1e-12)


@pytest.mark.parametrize(
    ("widths", "thickness", "area", "message"),
    [
        (np.full((2, 3), 0.4), np.ones((2, 3)), np.ones(2), "sum to <= 1"),
        (np.array([[-0.1, 0.2, 0.2]]), np.ones((1, 3)), np.ones(1), "widths_normalized must be >="),
        (np.full((1, 3), 0.2), -np.ones((1, 3)), np.ones(1), "thickness must be >="),
        (np.full((1, 3), 0.2), np.ones((1, 3)), np.zeros(1), "area must be >"),
        (np.full((1, 2), 0.2), np.ones((1, 3)), np.ones(1), "shape"),
        (np.full((2, 3), 0.2), np.ones((1, 3)), np.ones(2), "same cells"),
        (np.full((1, 3), np.nan), np.ones((1, 3)), np.ones(1), "finite"),
    ],
)
def test_cell_volume_rejects_bad_input(widths, thickness, area, message):
    with pytest.raises(ValueError, match=message):
        cell_volume(widths, thickness, area)


# --------------------------------------------------------------------------- critical widths (3.17)


def test_critical_widths_make_blocks_critical():
    rng = np.random.default_rng(7)
    tension, bending = rng.uniform(0, 5, size=(40, 3)), rng.uniform(0, 5, size=(40, 3))
    thickness = rng.uniform(0.2, 3.0, size=(40, 3))
    for sigma0 in (1.0, 40.0):
        width = critical_widths(tension, bending, thickness, sigma0)
        # sigma^t + h sigma^b with (3.15): g^t / (w h) + h * 6 g^b / (w h^3).
        stress = tension / (width * thickness) + thickness * 6 * bending / (width * thickness**3)
        np.testing.assert_allclose(stress, sigma0, rtol=1e-12)


def test_critical_widths_reject_bad_input():
    with pytest.raises(ValueError, match="block_tension"):
        critical_widths(-np.ones((1, 3)), np.ones((1, 3)), np.ones((1, 3)))
    with pytest.raises(ValueError, match="thickness must be >"):
        critical_widths(np.ones((1, 3)), np.ones((1, 3)), np.zeros((1, 3)))
    with pytest.raises(ValueError, match="sigma0"):
        critical_widths(np.ones((1, 3)), np.ones((1, 3)), np.ones((1, 3)), sigma0=0.0)


# --------------------------------------------------------------------------- closed forms of the local step


@pytest.mark.parametrize("sigma0", [1.0, 25.0])
def test_pure_tension_cell_is_a_solid_sheet(sigma0):
    """With g^b = 0, V >= A sum_i g^t_i / (sigma0 a_i) (Abel summation over the sorted
    thicknesses), reached by the filled cell of that uniform thickness: thin and wide (§3.3)."""
    rng = np.random.default_rng(8)
    heights, areas = random_cells(rng, 100)
    tension = rng.uniform(0.0, 0.3, size=(100, 3)) * sigma0 * heights
    sheet = (tension / (sigma0 * heights)).sum(axis=1)
    step = solve_local_step(tension, np.zeros((100, 3)), heights, areas, max_thickness=1.0, sigma0=sigma0)
    assert np.all(sheet <= 1.0)
    np.testing.assert_allclose(step.volume, areas * sheet, rtol=1e-9)
    loaded = tension > 0
    np.testing.assert_allclose(step.thickness[loaded], np.broadcast_to(sheet[:, None], (100, 3))[loaded], rtol=1e-9)
    np.testing.assert_allclose((step.width / heights).sum(axis=1), 1.0, rtol=1e-9)


def test_lone_tension_block_at_minimum_thickness():
    """One tensile block: V / A = alpha (2 - alpha z) falls with z, so the block is as thin
    as allowed: filled (y = 1) or, if that is thinner than h_min, at h_min."""
    heights, area = np.array([[4.0, 5.0, 6.0]]), np.array([9.0])
    tension = np.array([[2.0, 0.0, 0.0]])
    alpha = 2.0 / 4.0
    free = solve_local_step(tension, np.zeros((1, 3)), heights, area, max_thickness=3.0)
    assert free.thickness[0, 0] == pytest.approx(alpha)
    assert free.width[0, 0] == pytest.approx(4.0)
    assert free.volume[0] == pytest.approx(area[0] * alpha)
    bounded = solve_local_step(tension, np.zeros((1, 3)), heights, area, max_thickness=3.0, min_thickness=0.8)
    assert bounded.thickness[0, 0] == pytest.approx(0.8)
    assert bounded.width[0, 0] == pytest.approx(2.0 / 0.8)
    assert bounded.volume[0] == pytest.approx(area[0] * alpha * (2 - alpha / 0.8))
    np.testing.assert_array_equal(bounded.width[0, 1:], 0.0)
    np.testing.assert_array_equal(bounded.thickness[0, 1:], 0.8)


@pytest.mark.parametrize("share", [0.1, 0.9 * GOLDEN_THRESHOLD, 1.1 * GOLDEN_THRESHOLD, 0.8])
def test_lone_bending_block_is_thick_and_narrow_unless_wide(share):
    """One bending block: V / A = (2 - beta z^2) beta z is concave in z, so the block is
    at h_max (a rib, §3.3) or fills the cell; the rib wins while its width share y0 at
    h_max satisfies (2 - y0) sqrt(y0) < 1, i.e. y0 < (3 - sqrt 5) / 2."""
    max_thickness, sigma0, height, area = 2.0, 10.0, 5.0, 12.0
    bending_force = share * sigma0 * height * max_thickness**2 / 6
    step = solve_local_step(np.zeros((1, 3)), np.array([[0.0, bending_force, 0.0]]), np.array([[7.0, height, 6.0]]),
                            np.array([area]), max_thickness, sigma0=sigma0)
    if share < GOLDEN_THRESHOLD:
        assert step.thickness[0, 1] == pytest.approx(max_thickness)
        assert step.width[0, 1] == pytest.approx(6 * bending_force / (sigma0 * max_thickness**2))
        assert step.volume[0] == pytest.approx(area * (2 - share) * share * max_thickness)
    else:
        filled = np.sqrt(6 * bending_force / (sigma0 * height))
        assert step.thickness[0, 1] == pytest.approx(filled)
        assert step.width[0, 1] == pytest.approx(height)
        assert step.volume[0] == pytest.approx(area * filled)


def test_solution_follows_the_sides_and_the_force_scale():
    rng = np.random.default_rng(9)
    heights, areas = random_cells(rng, 80)
    tension, bending = random_forces(rng, heights, 1.0, 1.0, 0.08)
    reference = solve_local_step(tension, bending, heights, areas, 1.0, 0.2)
    order = [2, 0, 1]
    turned = solve_local_step(tension[:, order], bending[:, order], heights[:, order], areas, 1.0, 0.2)
    np.testing.assert_allclose(turned.volume, reference.volume, rtol=1e-9)
    scaled = solve_local_step(7 * tension, 7 * bending, heights, areas, 1.0, 0.2, sigma0=7.0)
    np.testing.assert_allclose(scaled.volume, reference.volume, rtol=1e-12)
    np.testing.assert_allclose(scaled.thickness, reference.thickness, rtol=1e-12)


# --------------------------------------------------------------------------- infeasible cells, unloaded blocks, bad input


def test_overfilled_cell_is_repaired_at_max_thickness():
    heights, areas = np.array([[2.0, 3.0, 4.0], [2.0, 3.0, 4.0]]), np.array([3.0, 3.0])
    tension = np.array([[5.0, 5.0, 5.0], [0.1, 0.0, 0.0]])
    bending = np.array([[1.0, 0.0, 9.0], [0.0, 0.0, 0.0]])
    step = solve_local_step(tension, bending, heights, areas, max_thickness=1.0, sigma0=1.0)
    np.testing.assert_array_equal(step.feasible, [False, True])
    for field in (step.thickness, step.width, step.volume, step.overload, step.candidate_thickness,
                  step.candidate_width, step.candidate_volume):
        assert np.all(np.isfinite(field))
    overfill = ((tension[0] + 6 * bending[0]) / heights[0]).sum()
    assert step.overload[0] == pytest.approx(overfill) and overfill > 1
    assert step.overload[1] == 1.0
    np.testing.assert_array_equal(step.thickness[0], 1.0)
    assert (step.width[0] / heights[0]).sum() == pytest.approx(1.0)
    assert step.volume[0] == pytest.approx(areas[0] * 1.0)
    assert step.candidate_count[0] == 1
    # Every block is overstressed by the same factor.
    stress = (tension[0] + 6 * bending[0]) / step.width[0]
    np.testing.assert_allclose(stress, overfill, rtol=1e-12)


@pytest.mark.parametrize("min_thickness", [0.0, 0.25])
def test_unloaded_blocks_have_no_width(min_thickness):
    heights, areas = np.full((3, 3), 4.0), np.full(3, 7.0)
    tension = np.array([[0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.0, 0.0, 0.0]])
    bending = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.1, 0.2]])
    step = solve_local_step(tension, bending, heights, areas, 1.0, min_thickness)
    assert np.all(np.isfinite(step.thickness)) and np.all(np.isfinite(step.width))
    unloaded = tension + bending == 0
    np.testing.assert_array_equal(step.width[unloaded], 0.0)
    np.testing.assert_array_equal(step.thickness[unloaded], min_thickness or 1.0)
    assert step.volume[0] == 0.0
    assert np.all(step.feasible)


def test_candidates_are_sorted_distinct_and_feasible():
    rng = np.random.default_rng(10)
    heights, areas = random_cells(rng, 200)
    tension, bending = random_forces(rng, heights, 1.0, 1.0, 0.05)
    for min_thickness in (0.0, 0.3):
        step = solve_local_step(tension, bending, heights, areas, 1.0, min_thickness, candidates=6)
        assert step.candidate_volume.shape == (200, 6) and step.candidate_thickness.shape == (200, 6, 3)
        assert np.all(np.diff(step.candidate_volume, axis=1) >= 0)
        np.testing.assert_array_equal(step.candidate_volume[:, 0], step.volume)
        np.testing.assert_array_equal(step.candidate_thickness[:, 0], step.thickness)
        np.testing.assert_array_equal(step.candidate_width[:, 0], step.width)
        assert np.all((step.candidate_count >= 1) & (step.candidate_count <= 6))
        assert np.any(step.candidate_count > 2)
        feasible = step.feasible
        for k in range(6):
            assert_satisfies_local_problem(
                tension[feasible], bending[feasible], heights[feasible], step.candidate_thickness[feasible, k],
                step.candidate_width[feasible, k], 1.0, min_thickness, 1.0)
            recomputed = cell_volume(step.candidate_width[:, k] / heights, step.candidate_thickness[:, k], areas)
            np.testing.assert_allclose(step.candidate_volume[:, k], recomputed, rtol=1e-12)
        for cell in range(200):
            count = step.candidate_count[cell]
            distinct = step.candidate_thickness[cell, :count]
            gaps = np.abs(distinct[:, None] - distinct[None]).max(axis=2) + np.eye(count)
            assert gaps.min() > 0
            # Padding repeats the last distinct candidate.
            np.testing.assert_array_equal(step.candidate_thickness[cell, count:], np.broadcast_to(distinct[-1], (6 - count, 3)))


GOOD = dict(block_tension=np.ones((2, 3)), block_bending=np.ones((2, 3)), heights=np.full((2, 3), 3.0),
            area=np.full(2, 4.0), max_thickness=1.0)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"block_tension": -np.ones((2, 3))}, "block_tension must be >="),
        ({"block_bending": np.array([[1.0, -1.0, 1.0], [1.0, 1.0, 1.0]])}, "block_bending must be >="),
        ({"heights": np.zeros((2, 3))}, "heights must be >"),
        ({"area": np.array([1.0, -1.0])}, "area must be >"),
        ({"block_tension": np.ones((2, 4))}, "block_tension must have shape"),
        ({"area": np.ones((2, 1))}, "area must have shape"),
        ({"heights": np.ones((3, 3))}, "same cells"),
        ({"heights": np.full((2, 3), np.inf)}, "heights must be finite"),
        ({"max_thickness": 0.0}, "max_thickness"),
        ({"min_thickness": -0.1}, "min_thickness"),
        ({"min_thickness": 2.0}, "min_thickness must be <= max_thickness"),
        ({"sigma0": -1.0}, "sigma0"),
        ({"candidates": 0}, "candidates"),
        ({"candidates": 2.5}, "candidates"),
    ],
)
def test_solve_local_step_rejects_bad_input(change, message):
    with pytest.raises(ValueError, match=message):
        solve_local_step(**{**GOOD, **change})


def _inverse_thickness(alpha, beta, y):
    """z >= 0 with alpha z + beta z^2 = y (3.17) for each block (y broadcast over rows)."""
    return 2 * y / (alpha + np.sqrt(alpha**2 + 4 * beta * y))


@pytest.mark.parametrize("min_thickness", [0.0, 0.3])
def test_every_family_minimum_is_a_candidate(min_thickness):
    """Prop. 1 cases 3-5 and the minimum-thickness edges: each one-parameter family of filled
    cells, sampled densely and independently (in widths), is no lighter than the lightest
    kept candidate of that family. The post-processing picks among these."""
    rng = np.random.default_rng(12)
    max_thickness, count = 1.0, 80
    heights, areas = random_cells(rng, count)
    tension = rng.lognormal(0.0, 1.5, size=(count, 3)) * 0.05 * heights
    bending = rng.lognormal(0.0, 1.5, size=(count, 3)) * 0.05 * heights / 6
    step = solve_local_step(tension, bending, heights, areas, max_thickness, min_thickness, candidates=40)
    low, high = 1 / max_thickness, (1 / min_thickness if min_thickness else np.inf)
    share = np.linspace(0, 1, 3001)
    checked = 0
    for cell in np.flatnonzero(step.feasible):
        alpha, beta = tension[cell] / heights[cell], 6 * bending[cell] / heights[cell]
        kept = step.candidate_count[cell]
        z_kept = 1 / step.candidate_thickness[cell, :kept]
        filled = np.abs((step.candidate_width[cell, :kept] / heights[cell]).sum(axis=1) - 1) <= 1e-9
        families = []
        for k in range(3):
            i, j = (k + 1) % 3, (k + 2) % 3
            # Block k at a thickness bound, blocks i and j sharing the rest of the cell.
            for bound in (low, high) if min_thickness else (low,):
                rest = 1 - bound * (alpha[k] + beta[k] * bound)
                if rest < 0:
                    continue
                y = np.empty((len(share), 3))
                y[:, i], y[:, j], y[:, k] = share * rest, (1 - share) * rest, 1 - rest
                z = _inverse_thickness(alpha, beta, y)
                z[:, k] = bound
                families.append((y, z, filled & (np.abs(z_kept[:, k] - bound) <= 1e-9 * bound)))
            # Blocks i and j of equal thickness, block k filling the rest.
            pair_alpha, pair_beta = alpha[i] + alpha[j], beta[i] + beta[j]
            u = low + share * (_inverse_thickness(pair_alpha, pair_beta, 1.0) - low)
            z = np.empty((len(u), 3))
            z[:, i] = z[:, j] = u
            y = z * (alpha + beta * z)
            y[:, k] = np.maximum(1 - u * (pair_alpha + pair_beta * u), 0.0)
            z[:, k] = _inverse_thickness(alpha[k], beta[k], y[:, k])
            families.append((y, z, filled & (np.abs(z_kept[:, i] - z_kept[:, j]) <= 1e-9 * z_kept[:, i])))
        for y, z, members in families:
            valid = np.all((z >= low * (1 - 1e-12)) & (z <= high * (1 + 1e-12)), axis=1)
            if not valid.any():
                continue
            sampled = cell_volume(y[valid], 1 / z[valid], np.full(valid.sum(), areas[cell]))
            assert members.any(), cell
            assert step.candidate_volume[cell, :kept][members].min() <= sampled.min() * (1 + 1e-9), cell
            checked += 1
    assert checked > 200
