"""Tests of the stress-optimal shell field (thesis 003 ch. 3 §3.6): operators, cone program, cross-field."""

from __future__ import annotations

import numpy as np
import pytest

from kernel.reinforcement.cross_field import (
    CrossField,
    StrainField,
    complete_cross_field,
    components_to_tensors,
    dihedral_angles,
    field_problem_operators,
    optimize_strain_field,
    salient_faces,
    strain_directions,
    stress_cross_field,
)

SOLVER_TOLERANCE = 1e-7
"""Clarabel stops at feasibility 1e-8 relative; strains are checked to 1e-7 of eps_0 beyond eps_0 (1 + 1e-6)."""


def plate(columns: int, rows: int, length: float, width: float, jitter: float = 0.0, seed: int = 0):
    """A flat grid in z = 0 of columns x rows quads split along a diagonal, (V, F), normals +z.

    ``jitter`` moves interior vertices by up to that share of a cell at random.
    """
    xs, ys = np.meshgrid(np.linspace(0, length, columns + 1), np.linspace(0, width, rows + 1), indexing="ij")
    vertices = np.c_[xs.ravel(), ys.ravel(), np.zeros(xs.size)]
    if jitter:
        interior = (xs.ravel() > 0) & (xs.ravel() < length) & (ys.ravel() > 0) & (ys.ravel() < width)
        offsets = np.random.default_rng(seed).uniform(-jitter, jitter, (interior.sum(), 2))
        vertices[interior, :2] += offsets * [length / columns, width / rows]
    index = np.arange(xs.size).reshape(xs.shape)
    corner = index[:-1, :-1].ravel()
    right, up, diagonal = index[1:, :-1].ravel(), index[:-1, 1:].ravel(), index[1:, 1:].ravel()
    faces = np.concatenate([np.c_[corner, right, diagonal], np.c_[corner, diagonal, up]])
    return vertices, faces


def cylinder(around: int, along: int, radius: float, height: float):
    """An open cylinder about z, outward normals, (V, F)."""
    angles = 2 * np.pi * np.arange(around) / around
    heights = np.linspace(0, height, along + 1)
    vertices = np.array([(radius * np.cos(a), radius * np.sin(a), z) for z in heights for a in angles])
    faces = []
    for level in range(along):
        for step in range(around):
            a, b = level * around + step, level * around + (step + 1) % around
            faces += [(a, b, b + around), (a, b + around, a + around)]
    return vertices, np.array(faces)


def surface_eigenvalues(field: StrainField, vertices, faces) -> np.ndarray:
    """Principal strains (2, m, 2) of both surfaces, recomputed from the displacements with the operators."""
    operators = field_problem_operators(vertices, faces)
    flat = field.displacements.reshape(-1)
    tensile = components_to_tensors(operators.tensile @ flat)
    bending = components_to_tensors(operators.bending @ flat)
    half = 0.5 * field.thickness
    return np.stack([np.linalg.eigvalsh(tensile + half * bending), np.linalg.eigvalsh(tensile - half * bending)])


def cross_angle_error(directions: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Angle (degrees) between each cross (direction and its 90 degree turn) and the nearest of axis and its turn."""
    cosine = np.clip(np.abs(directions @ axis), 0, 1)
    angle = np.degrees(np.arccos(cosine))
    return np.minimum(angle, 90 - angle)


# --- 1. plate in pure tension -------------------------------------------------------------


@pytest.mark.parametrize("jitter", [0.0, 0.25])
def test_plate_in_tension_follows_principal_stress_directions(jitter):
    vertices, faces = plate(12, 6, 120.0, 60.0, jitter=jitter)
    fixed = np.flatnonzero(vertices[:, 0] == 0)
    forces = np.zeros_like(vertices)
    loaded = vertices[:, 0] == 120.0
    forces[loaded, 0] = 2.0
    bound = 1e-3
    result = stress_cross_field(vertices, faces, fixed, forces, thickness=1.0, strain_bound=bound)
    assert isinstance(result, CrossField)
    field = result.strain_field
    assert field.status in ("Solved", "AlmostSolved")
    # Along every line y = const the x-strain is at most eps_0, so u_x(120) <= 120 eps_0, which the
    # uniform stretch reaches: the optimum f.u is eps_0 * 120 * sum(f_x).
    assert field.objective > 0
    assert field.objective == pytest.approx(bound * 120.0 * forces[:, 0].sum(), rel=1e-6)
    # Principal stress directions of uniaxial tension are x and y: salient crosses follow them.
    salient = result.salient
    assert salient.mean() > 0.8
    errors = cross_angle_error(result.directions[salient], np.array([1.0, 0, 0]))
    assert np.mean(errors < 3.0) >= 0.95, f"{np.mean(errors < 3.0):.2f} of the salient faces within 3 degrees"


# --- 2./3. the constraints of (3.14) at the solution ----------------------------------------


def _tension_case():
    vertices, faces = plate(12, 6, 120.0, 60.0, jitter=0.2, seed=1)
    forces = np.zeros_like(vertices)
    forces[vertices[:, 0] == 120.0] = (1.0, 0.5, 0.0)
    return vertices, faces, np.flatnonzero(vertices[:, 0] == 0), forces, 1.0


def _bending_case():
    vertices, faces = plate(12, 6, 120.0, 60.0)
    forces = np.zeros_like(vertices)
    forces[:, 2] = -0.1
    return vertices, faces, np.flatnonzero(vertices[:, 0] <= 10.0), forces, 2.0


def _cylinder_case():
    vertices, faces = cylinder(16, 8, 20.0, 60.0)
    forces = np.zeros_like(vertices)
    top = vertices[:, 2] == 60.0
    forces[top] = (1.0, 0.0, -0.5)
    return vertices, faces, np.flatnonzero(vertices[:, 2] == 0), forces, 1.5


@pytest.mark.parametrize("case", [_tension_case, _bending_case, _cylinder_case], ids=["tension", "bending", "cylinder"])
@pytest.mark.parametrize("bound", [1.0, 2e-3])
def test_every_cone_constraint_holds_at_the_solution(case, bound):
    vertices, faces, fixed, forces, thickness = case()
    field = optimize_strain_field(vertices, faces, fixed, forces, thickness, strain_bound=bound)
    eigenvalues = surface_eigenvalues(field, vertices, faces)
    assert np.abs(eigenvalues).max() <= bound * (1 + 1e-6) + SOLVER_TOLERANCE * bound
    # Optimality pushes some strain to the bound.
    assert np.abs(eigenvalues).max() >= bound * (1 - 1e-6)
    # The stored surface strains are those of the displacements, and supports do not move.
    np.testing.assert_allclose(np.linalg.eigvalsh(field.top_strain), eigenvalues[0], atol=1e-12 + 1e-9 * bound)
    assert np.all(field.displacements[fixed] == 0)
    assert field.objective == pytest.approx(float(np.sum(forces * field.displacements)))
    assert field.objective > 0


def test_optimum_scales_with_bound_and_load():
    vertices, faces, fixed, forces, thickness = _cylinder_case()
    base = optimize_strain_field(vertices, faces, fixed, forces, thickness)
    scaled = optimize_strain_field(vertices, faces, fixed, 7.0 * forces, thickness, strain_bound=0.01)
    assert scaled.objective == pytest.approx(7.0 * 0.01 * base.objective, rel=1e-6)


def test_cantilever_bending_reaches_the_discrete_closed_form():
    """A plate clamped along two columns, loaded out of plane at its free edge.

    Each triangle has one edge along y; its bending strain is theta / d there, so
    |theta| <= 2 eps_0 d / h and the tip deflection is at most sum_e theta_max (L - x_e)
    over the interior y-edges x_e = 10, ..., 110, reached by bending every hinge fully.
    """
    vertices, faces = plate(12, 6, 120.0, 60.0)
    fixed = np.flatnonzero(vertices[:, 0] <= 10.0)
    forces = np.zeros_like(vertices)
    tip = vertices[:, 0] == 120.0
    forces[tip, 2] = -1.5
    thickness, bound, cell = 2.0, 1e-3, 10.0
    field = optimize_strain_field(vertices, faces, fixed, forces, thickness, strain_bound=bound)
    hinge_positions = np.arange(10.0, 120.0, cell)
    deflection = np.sum(2 * bound * cell / thickness * (120.0 - hinge_positions))
    assert field.objective == pytest.approx(1.5 * tip.sum() * deflection, rel=1e-6)
    assert np.all(field.displacements[tip, 2] < 0)
    assert np.abs(field.bending_strain).max() == pytest.approx(2 * bound / thickness, rel=1e-6)
    assert np.abs(field.tensile_strain).max() < 1e-6 * bound
    # Bending: the two surfaces strain oppositely.
    np.testing.assert_allclose(field.top_strain, -field.bottom_strain, atol=1e-6 * bound)
    eigenvalues = surface_eigenvalues(field, vertices, faces)
    assert np.abs(eigenvalues).max() <= bound * (1 + 1e-6) + SOLVER_TOLERANCE * bound


# --- 4. the strain operators in closed form ----------------------------------------------


def _curved_mesh():
    vertices, faces = plate(6, 5, 60.0, 50.0, jitter=0.2, seed=3)
    vertices[:, 2] = 0.01 * (vertices[:, 0] - 30) ** 2 - 0.004 * (vertices[:, 1] - 20) ** 2
    return vertices, faces


@pytest.mark.parametrize("mesh", [_curved_mesh, lambda: cylinder(10, 4, 15.0, 30.0)], ids=["saddle", "cylinder"])
def test_rigid_motions_strain_nothing(mesh):
    vertices, faces = mesh()
    operators = field_problem_operators(vertices, faces)
    rotation = np.array([0.3, -0.7, 0.2])
    for motion in (np.broadcast_to([1.0, -2.0, 0.5], vertices.shape), np.cross(rotation, vertices - [3.0, 1.0, -2.0])):
        flat = np.ascontiguousarray(motion).reshape(-1)
        scale = np.abs(flat).max()
        assert np.abs(operators.tensile @ flat).max() < 1e-12 * scale
        assert np.abs(operators.bending @ flat).max() < 1e-12 * scale
        assert np.abs(operators.dihedral @ flat).max() < 1e-12 * scale


@pytest.mark.parametrize("mesh", [_curved_mesh, lambda: cylinder(10, 4, 15.0, 30.0)], ids=["saddle", "cylinder"])
def test_uniform_stretch_gives_its_strain_in_every_face_frame(mesh):
    vertices, faces = mesh()
    operators = field_problem_operators(vertices, faces)
    stretch = 0.003
    motion = np.zeros_like(vertices)
    motion[:, 0] = stretch * vertices[:, 0]
    strain = components_to_tensors(operators.tensile @ motion.reshape(-1))
    # grad u = stretch e_x e_x^T, so eps = stretch d d^T with d the frame coordinates of e_x.
    in_frame = operators.frames[:, :, 0]
    np.testing.assert_allclose(strain, stretch * in_frame[:, :, None] * in_frame[:, None, :], atol=1e-15)
    # Flat and x-aligned frames: diag(stretch, 0).
    flat_vertices, flat_faces = plate(3, 2, 30.0, 20.0)
    flat = field_problem_operators(flat_vertices, flat_faces)
    motion = np.zeros_like(flat_vertices)
    motion[:, 0] = stretch * flat_vertices[:, 0]
    first_along_x = np.abs(flat.frames[:, 0, 0] - 1) < 1e-12
    tensors = components_to_tensors(flat.tensile @ motion.reshape(-1))[first_along_x]
    np.testing.assert_allclose(tensors, np.broadcast_to(np.diag([stretch, 0.0]), tensors.shape), atol=1e-15)


def test_frames_are_orthonormal_tangent_frames():
    vertices, faces = _curved_mesh()
    operators = field_problem_operators(vertices, faces)
    gram = np.einsum("mij,mkj->mik", operators.frames, operators.frames)
    np.testing.assert_allclose(gram, np.broadcast_to(np.eye(2), gram.shape), atol=1e-12)
    np.testing.assert_allclose(np.einsum("mij,mj->mi", operators.frames, operators.normals), 0, atol=1e-12)
    corners = vertices[faces]
    doubled = np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1)
    np.testing.assert_allclose(operators.areas, 0.5 * doubled)


def test_dihedral_gradient_is_the_derivative_of_the_dihedral_angle():
    vertices, faces = _curved_mesh()
    operators = field_problem_operators(vertices, faces)
    direction = np.random.default_rng(5).normal(size=vertices.shape)
    step = 1e-6
    difference = (
        dihedral_angles(vertices + step * direction, operators.hinges) - dihedral_angles(vertices - step * direction, operators.hinges)
    ) / (2 * step)
    np.testing.assert_allclose(operators.dihedral @ direction.reshape(-1), difference, rtol=1e-5, atol=1e-8)


def test_dihedral_angle_is_positive_on_convex_hinges():
    vertices, faces = cylinder(12, 2, 10.0, 10.0)  # outward normals: convex around
    operators = field_problem_operators(vertices, faces)
    angles = dihedral_angles(vertices, operators.hinges)
    along_circle = np.abs(vertices[operators.hinges[:, 0], 2] - vertices[operators.hinges[:, 1], 2]) > 0
    vertical = along_circle & (np.abs(angles) > 1e-9)
    assert vertical.any() and np.all(angles[vertical] > 0)
    np.testing.assert_allclose(angles[vertical], 2 * np.pi / 12)


def test_bending_a_flat_plate_towards_its_normal_shortens_the_top():
    """w = kappa x^2 / 2 on a grid: every face whose y-edge is interior has eps^b = -kappa e_x e_x^T."""
    vertices, faces = plate(8, 3, 80.0, 30.0)
    operators = field_problem_operators(vertices, faces)
    curvature = 1e-3
    motion = np.zeros_like(vertices)
    motion[:, 2] = 0.5 * curvature * vertices[:, 0] ** 2
    bending = components_to_tensors(operators.bending @ motion.reshape(-1))
    corners = vertices[faces]
    # The face's edge along y lies at the x both of its ends share.
    y_edge_x = np.array([next(c[k, 0] for k in range(3) if c[k, 0] == c[(k + 1) % 3, 0]) for c in corners])
    interior = (y_edge_x > 0) & (y_edge_x < 80.0)
    along_x = operators.frames[:, :, 0]
    expected = -curvature * along_x[:, :, None] * along_x[:, None, :]
    np.testing.assert_allclose(bending[interior], expected[interior], atol=1e-12)
    np.testing.assert_allclose(bending[~interior], 0, atol=1e-15)
    assert np.abs(operators.tensile @ motion.reshape(-1)).max() < 1e-12


# --- 5. errors and degenerate loads ------------------------------------------------------


def test_missing_supports_raise():
    vertices, faces, _, forces, thickness = _tension_case()
    with pytest.raises(ValueError, match="supports"):
        optimize_strain_field(vertices, faces, np.array([], dtype=int), forces, thickness)
    # One fixed line lets the plate turn about it: a mechanism for an out-of-plane load.
    vertices, faces, _, forces, thickness = _bending_case()
    with pytest.raises(ValueError, match="supports"):
        optimize_strain_field(vertices, faces, np.flatnonzero(vertices[:, 0] == 0), forces, thickness)


def test_zero_forces_give_zero_displacements():
    vertices, faces, fixed, forces, thickness = _cylinder_case()
    for load in (np.zeros_like(forces), np.where(np.isin(np.arange(len(forces)), fixed)[:, None], [1.0, 2.0, 0.0], 0.0)):
        field = optimize_strain_field(vertices, faces, fixed, load, thickness)
        assert field.status == "ZeroLoad"
        assert np.all(field.displacements == 0) and field.objective == 0
        assert not salient_faces(field).any()
    result = stress_cross_field(vertices, faces, fixed, np.zeros_like(forces), thickness)
    assert not result.salient.any()
    np.testing.assert_allclose(np.linalg.norm(result.directions, axis=1), 1)


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda v, f, x, p: (v, np.vstack([f, [[0, 1, len(v)]]]), x, p), "faces index"),
        (lambda v, f, x, p: (v, f.astype(float), x, p), "integer"),
        (lambda v, f, x, p: (v, f[:, :2], x, p), "faces must"),
        (lambda v, f, x, p: (v[:, :2], f, x, p), "vertices must"),
        (lambda v, f, x, p: (v, f, x, p[:-1]), "forces must have shape"),
        (lambda v, f, x, p: (v, f, x, p[:, :2]), "forces must have shape"),
        (lambda v, f, x, p: (v, f, np.array([len(v)]), p), "fixed"),
        (lambda v, f, x, p: (v, np.vstack([f, f[:1]]), x, p), "same way"),
        (lambda v, f, x, p: (v, np.vstack([f[:1], f[1:, ::-1]]), x, p), "same way"),
        (lambda v, f, x, p: (v, np.vstack([f, [[0, 0, 1]]]), x, p), "repeats"),
    ],
)
def test_bad_input_raises(change, message):
    vertices, faces, fixed, forces, thickness = _tension_case()
    with pytest.raises(ValueError, match=message):
        optimize_strain_field(*change(vertices, faces, fixed, forces), thickness)


def test_bad_values_raise():
    vertices, faces, fixed, forces, _ = _tension_case()
    with pytest.raises(ValueError, match="thickness"):
        optimize_strain_field(vertices, faces, fixed, forces, -1.0)
    with pytest.raises(ValueError, match="strain_bound"):
        optimize_strain_field(vertices, faces, fixed, forces, 1.0, strain_bound=0.0)
    flat_degenerate = vertices.copy()
    flat_degenerate[faces[0, 2]] = 0.5 * (flat_degenerate[faces[0, 0]] + flat_degenerate[faces[0, 1]])
    with pytest.raises(ValueError, match="degenerate"):
        optimize_strain_field(flat_degenerate, faces, fixed, forces, 1.0)
    stray = np.vstack([vertices, [[500.0, 0, 0]]])
    stray_forces = np.vstack([forces, [[1.0, 0, 0]]])
    with pytest.raises(ValueError, match="no face"):
        optimize_strain_field(stray, faces, fixed, stray_forces, 1.0)
    field = optimize_strain_field(vertices, faces, fixed, forces, 1.0)
    with pytest.raises(ValueError, match="critical"):
        salient_faces(field, critical=1.5)
    with pytest.raises(ValueError, match="anisotropy"):
        salient_faces(field, anisotropy=0.0)
    with pytest.raises(ValueError, match="salient must"):
        complete_cross_field(vertices, faces, np.zeros((len(faces), 3)), np.zeros(len(faces)))
    with pytest.raises(ValueError, match="no tangent direction"):
        complete_cross_field(vertices, faces, np.tile([0, 0, 1.0], (len(faces), 1)), np.ones(len(faces), dtype=bool))


# --- 6. completion of the cross-field ------------------------------------------------------


@pytest.mark.parametrize("mesh", [_curved_mesh, lambda: cylinder(16, 6, 20.0, 50.0)], ids=["saddle", "cylinder"])
def test_complete_cross_field_keeps_salient_faces_and_is_tangent(mesh):
    vertices, faces = mesh()
    operators = field_problem_operators(vertices, faces)
    rng = np.random.default_rng(2)
    salient = rng.random(len(faces)) < 0.2
    angles = rng.uniform(0, np.pi, len(faces))
    directions = np.cos(angles)[:, None] * operators.frames[:, 0] + np.sin(angles)[:, None] * operators.frames[:, 1]
    directions = 3.0 * directions + 0.5 * operators.normals  # length and normal part are dropped
    completed = complete_cross_field(vertices, faces, directions, salient)
    np.testing.assert_allclose(np.linalg.norm(completed, axis=1), 1, atol=1e-12)
    np.testing.assert_allclose(np.einsum("ij,ij->i", completed, operators.normals), 0, atol=1e-9)
    expected = np.cos(angles)[:, None] * operators.frames[:, 0] + np.sin(angles)[:, None] * operators.frames[:, 1]
    np.testing.assert_allclose(completed[salient], expected[salient], atol=1e-12)
    # No salient face: the smoothest cross-field, still unit and tangent; on a flat grid it is constant.
    smooth = complete_cross_field(vertices, faces, directions, np.zeros(len(faces), dtype=bool))
    np.testing.assert_allclose(np.linalg.norm(smooth, axis=1), 1, atol=1e-12)
    np.testing.assert_allclose(np.einsum("ij,ij->i", smooth, operators.normals), 0, atol=1e-9)


def test_smoothest_cross_field_of_a_flat_plate_is_constant():
    vertices, faces = plate(6, 4, 60.0, 40.0)
    smooth = complete_cross_field(vertices, faces, np.zeros((len(faces), 3)), np.zeros(len(faces), dtype=bool))
    assert cross_angle_error(smooth, smooth[0]).max() < 1e-6


def test_completion_of_one_direction_spreads_it_on_a_flat_plate():
    vertices, faces = plate(8, 4, 80.0, 40.0)
    salient = np.zeros(len(faces), dtype=bool)
    salient[:4] = True
    axis = np.array([np.cos(0.4), np.sin(0.4), 0.0])
    completed = complete_cross_field(vertices, faces, np.tile(axis, (len(faces), 1)), salient)
    assert cross_angle_error(completed, axis).max() < 1e-6


def test_strain_directions_of_a_bent_cylinder_are_tangent_units():
    vertices, faces, fixed, forces, thickness = _cylinder_case()
    result = stress_cross_field(vertices, faces, fixed, forces, thickness)
    field = result.strain_field
    directions = strain_directions(field)
    for vectors in (directions, result.directions):
        np.testing.assert_allclose(np.linalg.norm(vectors, axis=1), 1, atol=1e-12)
        np.testing.assert_allclose(np.einsum("ij,ij->i", vectors, field.normals), 0, atol=1e-9)
    assert result.salient.any()
    np.testing.assert_allclose(result.directions[result.salient], directions[result.salient], atol=1e-12)
    # A salient face has a principal strain near eps_0 on one of its surfaces.
    eigenvalues = surface_eigenvalues(field, vertices, faces)
    assert np.all(np.abs(eigenvalues).max(axis=(0, 2))[result.salient] >= 0.9 * field.strain_bound)


@pytest.mark.parametrize("case", [_tension_case, _bending_case, _cylinder_case], ids=["tension", "bending", "cylinder"])
def test_load_shares_sum_to_the_objective_and_sit_where_strains_are_critical(case):
    vertices, faces, fixed, forces, thickness = case()
    field = optimize_strain_field(vertices, faces, fixed, forces, thickness)
    assert np.all(field.load_share >= -1e-9 * field.objective)
    assert field.load_share.sum() == pytest.approx(field.objective, rel=1e-6)
    # Complementary slackness: a surface that carries load has a critical principal strain.
    eigenvalues = surface_eigenvalues(field, vertices, faces)  # (surface, face, 2)
    carrying = field.load_share.T > 1e-4 * field.load_share.max()
    assert np.all(np.abs(eigenvalues).max(axis=2)[carrying] >= 1 - 1e-5)
    # The salient faces are among those (the default threshold leaves out unstressed faces here).
    assert np.all(carrying.any(axis=0)[salient_faces(field)])


def test_membrane_without_thickness_carries_in_plane_loads_only():
    vertices, faces = plate(12, 6, 120.0, 60.0, jitter=0.2, seed=4)
    fixed = np.flatnonzero(vertices[:, 0] == 0)
    forces = np.zeros_like(vertices)
    forces[vertices[:, 0] == 120.0, 0] = 1.0
    field = optimize_strain_field(vertices, faces, fixed, forces, 0.0)
    assert field.objective == pytest.approx(120.0 * forces[:, 0].sum(), rel=1e-6)
    np.testing.assert_allclose(field.top_strain, field.bottom_strain)
    forces[:, 2] = -0.1
    with pytest.raises(ValueError, match="supports.*thickness 0"):
        optimize_strain_field(vertices, faces, fixed, forces, 0.0)
