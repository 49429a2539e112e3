"""The finite-element check: beam closed forms, energy principles, scalings, the equal-volume slab, the raises."""

from __future__ import annotations

import importlib.util
import sys

import numpy as np
import pytest
import trimesh

pytest.importorskip("skfem", reason="the finite-element check needs scikit-fem (pip install 'scikit-fem>=12')")

from kernel.core.errors import GeometryError  # noqa: E402
from kernel.mesh.io import MeshError, check_mesh  # noqa: E402
from kernel.samples.shells import grid_plate  # noqa: E402
from kernel.reinforcement.fea.plain_shell_mesh import (  # noqa: E402
    constant_thickness_slab,
    equal_volume_slab,
    equal_volume_slab_tets,
    slab_tets,
    subdivided_surface,
)
from kernel.reinforcement.fea.solid import linear_elastic_compliance, mean_thickness, plain_shell_compliance, solve_compliance  # noqa: E402
from kernel.mesh.tetrahedra import boundary_of, tetrahedralize  # noqa: E402

LENGTH, WIDTH, HEIGHT = 100.0, 10.0, 10.0
YOUNGS_MODULUS, POISSON_RATIO = 2000.0, 0.3
FORCE = 10.0
AREA = WIDTH * HEIGHT
SECOND_MOMENT = WIDTH * HEIGHT**3 / 12.0
SHEAR_MODULUS = YOUNGS_MODULUS / (2.0 * (1.0 + POISSON_RATIO))
SHEAR_COEFFICIENT = 10.0 * (1.0 + POISSON_RATIO) / (12.0 + 11.0 * POISSON_RATIO)
"""Cowper's shear coefficient of a rectangular section."""

TIP = np.array([[LENGTH, 0.0, 0.0]])
"""The centre of the free end; a 4 mm load radius keeps the patch on the end face."""


def _clamped_root(points: np.ndarray) -> np.ndarray:
    return points[:, 0] < 0.01


def _box_surface() -> trimesh.Trimesh:
    box = trimesh.creation.box((LENGTH, WIDTH, HEIGHT))
    box.apply_translation((LENGTH / 2.0, 0.0, 0.0))
    return box


@pytest.fixture(scope="module")
def fine_beam():
    """The 100 x 10 x 10 mm beam in quadratic tetrahedra of edge 2.5 mm (about 5.8k, 28k DOF)."""
    box = _box_surface()
    return tetrahedralize(box.vertices, box.faces, edge_length=2.5, envelope=0.05)


@pytest.fixture(scope="module")
def coarse_beam():
    """The same beam at edge 5 mm (about 300 tetrahedra) for the exact identities."""
    box = _box_surface()
    return tetrahedralize(box.vertices, box.faces, edge_length=5.0, envelope=0.1)


def _solve(mesh, forces=((0.0, 0.0, -FORCE),), points=TIP, **overrides):
    arguments = dict(fixed=_clamped_root, loads=(points, np.asarray(forces, dtype=float)),
                     youngs_modulus=YOUNGS_MODULUS, poisson_ratio=POISSON_RATIO, load_radius=4.0)
    return solve_compliance(mesh.vertices, mesh.tets, **{**arguments, **overrides})


needs_cholespy = pytest.mark.skipif(importlib.util.find_spec("cholespy") is None,
                                    reason="solver='cholmod' needs the fea-large extra (cholespy)")
"""CI installs only the test extra, so it skips the CHOLMOD cases."""
CHOLMOD = pytest.param("cholmod", marks=needs_cholespy)


@pytest.mark.parametrize("solver", ["superlu", CHOLMOD])
def test_cantilever_tip_deflection_matches_timoshenko(fine_beam, solver):
    result = _solve(fine_beam, solver=solver)
    euler_bernoulli = FORCE * LENGTH**3 / (3.0 * YOUNGS_MODULUS * SECOND_MOMENT)
    timoshenko = euler_bernoulli + FORCE * LENGTH / (SHEAR_COEFFICIENT * SHEAR_MODULUS * AREA)
    deflection = -result.load_displacements[0, 2]
    # Measured 0.993 of Timoshenko (1.0002 of Euler-Bernoulli): the clamped root
    # also stops the section from warping, so 3-D lies a little below Timoshenko.
    assert deflection == pytest.approx(timoshenko, rel=0.02)
    assert result.compliance == pytest.approx(FORCE * deflection, rel=1e-12)


def test_axial_bar_stretches_by_force_length_over_stiffness(fine_beam):
    # The force spread over the whole end face: 16 loads at the centres of a 4 x 4
    # grid, patches of 1.2 mm (short of the side faces). Measured 0.997-1.003 over
    # eight meshes; a single 4 mm disc gives 1.000-1.007 (its local give).
    centres = np.array([-3.75, -1.25, 1.25, 3.75])
    across, up = np.meshgrid(centres, centres)
    points = np.column_stack([np.full(16, LENGTH), across.ravel(), up.ravel()])
    result = _solve(fine_beam, forces=np.tile([FORCE / 16.0, 0.0, 0.0], (16, 1)), points=points, load_radius=1.2)
    stretch = result.compliance / FORCE  # the force-weighted mean of the end's displacement
    assert stretch == pytest.approx(FORCE * LENGTH / (YOUNGS_MODULUS * AREA), rel=0.01)


def test_quadratic_elements_are_more_compliant_than_linear(coarse_beam):
    # The linear space lies inside the quadratic one on the same mesh, supports
    # and traction, so by the minimum of potential energy c(P1) <= c(P2).
    # Linear tetrahedra lock in bending (measured 0.35-0.7 of quadratic here).
    quadratic, linear = _solve(coarse_beam, order=2), _solve(coarse_beam, order=1)
    assert linear.compliance < quadratic.compliance
    assert linear.dof_count < quadratic.dof_count


def test_compliance_scales_as_inverse_modulus_and_force_squared(coarse_beam):
    reference = _solve(coarse_beam)
    stiffer = _solve(coarse_beam, youngs_modulus=3.0 * YOUNGS_MODULUS)
    heavier = _solve(coarse_beam, forces=((0.0, 0.0, -2.0 * FORCE),))
    assert stiffer.compliance == pytest.approx(reference.compliance / 3.0, rel=1e-9)
    assert heavier.compliance == pytest.approx(4.0 * reference.compliance, rel=1e-9)
    np.testing.assert_allclose(heavier.load_displacements, 2.0 * reference.load_displacements, rtol=1e-9, atol=1e-12)


def test_loads_superpose_and_compliance_is_work(coarse_beam):
    points = np.array([[LENGTH, 0.0, 0.0], [60.0, 0.0, HEIGHT / 2.0]])
    forces = np.array([[0.0, 3.0, -FORCE], [1.0, 0.0, -4.0]])
    both = _solve(coarse_beam, forces=forces, points=points, load_radius=3.0)
    assert both.compliance == pytest.approx(float((forces * both.load_displacements).sum()), rel=1e-12)
    # u(both) = u(first) + u(second) everywhere, so at both load patches too.
    first = _solve(coarse_beam, forces=forces * [[1.0], [0.0]], points=points, load_radius=3.0)
    second = _solve(coarse_beam, forces=forces * [[0.0], [1.0]], points=points, load_radius=3.0)
    np.testing.assert_allclose(both.load_displacements, first.load_displacements + second.load_displacements,
                               rtol=1e-9, atol=1e-12)
    # A zero force adds nothing: the first load alone gives the same work.
    alone = _solve(coarse_beam, forces=forces[:1], points=points[:1], load_radius=3.0)
    assert alone.compliance == pytest.approx(first.compliance, rel=1e-12)


def test_compliance_is_invariant_under_a_rigid_motion(coarse_beam):
    angle = np.radians(37.0)
    rotation = np.array([[np.cos(angle), -np.sin(angle), 0.0], [np.sin(angle), np.cos(angle), 0.0], [0.0, 0.0, 1.0]])
    shift = np.array([5.0, -3.0, 12.0])
    moved = coarse_beam.vertices @ rotation.T + shift
    reference = _solve(coarse_beam)
    result = solve_compliance(
        moved, coarse_beam.tets,
        fixed=lambda points: _clamped_root((points - shift) @ rotation),
        loads=(TIP @ rotation.T + shift, np.array([[0.0, 0.0, -FORCE]]) @ rotation.T),
        youngs_modulus=YOUNGS_MODULUS, poisson_ratio=POISSON_RATIO, load_radius=4.0,
    )
    assert result.compliance == pytest.approx(reference.compliance, rel=1e-9)
    assert result.fixed_node_count == reference.fixed_node_count


def test_end_to_end_meshes_and_counts():
    box = _box_surface()
    stages = []
    result = linear_elastic_compliance(
        box.vertices, box.faces, fixed=_clamped_root, loads=(TIP, np.array([[0.0, 0.0, -FORCE]])),
        youngs_modulus=YOUNGS_MODULUS, poisson_ratio=POISSON_RATIO, edge_length=5.0, load_radius=4.0,
        progress=lambda done, total, message: stages.append((done, total)),
    )
    assert stages == [(done, 4) for done in range(5)]
    assert result.edge_length == 5.0 and result.load_radius == 4.0
    assert result.volume == pytest.approx(LENGTH * WIDTH * HEIGHT, rel=1e-3)
    assert result.dof_count % 3 == 0 and result.free_dof_count < result.dof_count
    assert result.dof_count - result.free_dof_count == 3 * result.fixed_node_count
    assert set(result.seconds) == {"mesh", "assemble", "solve"} and result.total_seconds > 0
    euler_bernoulli = FORCE * LENGTH**3 / (3.0 * YOUNGS_MODULUS * SECOND_MOMENT)
    assert result.compliance / FORCE == pytest.approx(euler_bernoulli, rel=0.04)  # measured 0.989 at edge 5


def test_thin_strip_at_one_element_through_thickness_bends_between_beam_and_plate():
    """A 40 x 10 x 1 mm strip at the default edge (its thickness): Euler-Bernoulli with
    E (a narrow beam) and with E / (1 - nu^2) (a wide plate) bound the tip deflection."""
    length, width, thickness = 40.0, 10.0, 1.0
    surface = equal_volume_slab(*grid_plate(length, width, 8, 2), length * width * thickness)
    half_area = length * width + thickness * (length + width)
    assert mean_thickness(*surface) == pytest.approx(length * width * thickness / half_area)
    result = linear_elastic_compliance(
        *surface, fixed=lambda points: points[:, 0] < 0.01,
        loads=(np.array([[length, width / 2.0, 0.0]]), np.array([[0.0, 0.0, -1.0]])),
        youngs_modulus=YOUNGS_MODULUS, poisson_ratio=POISSON_RATIO, load_radius=0.5,
    )
    beam = length**3 / (3.0 * YOUNGS_MODULUS * width * thickness**3 / 12.0)
    plate = beam * (1.0 - POISSON_RATIO**2)
    assert plate < -result.load_displacements[0, 2] < 1.02 * beam


# --- the equal-volume slab ---------------------------------------------------------


@pytest.mark.parametrize("side, top, bottom", [("both", 0.75, -0.75), ("front", 1.5, 0.0), ("back", 0.0, -1.5)])
def test_slab_of_a_flat_plate_has_the_closed_form_volume_and_is_watertight(side, top, bottom):
    vertices, faces = grid_plate(80.0, 38.0, 12, 5)
    volume = 80.0 * 38.0 * 1.5
    slab_vertices, slab_faces = equal_volume_slab(vertices, faces, volume, side)
    check = check_mesh(slab_vertices, slab_faces)
    assert check.problems() == []
    assert check.volume == pytest.approx(volume, rel=1e-12)
    assert slab_vertices[:, 2].max() == pytest.approx(top) and slab_vertices[:, 2].min() == pytest.approx(bottom)
    boundary_edges = 2 * (12 + 5)
    assert len(slab_faces) == 2 * len(faces) + 2 * boundary_edges


def test_slab_of_a_curved_cap_matches_the_volume():
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=20.0)
    cap = sphere.submesh([np.flatnonzero(sphere.triangles_center[:, 2] > 5.0)], append=True)
    volume = 700.0
    slab_vertices, slab_faces = equal_volume_slab(cap.vertices, cap.faces, volume)
    check = check_mesh(slab_vertices, slab_faces)
    assert check.problems() == []
    assert check.volume == pytest.approx(volume, rel=1e-12)
    # One thickness everywhere, near h_eq = V / A: a smooth centred offset encloses
    # A h + O(h^3 K); on this faceted cap the vertex normals are not the face
    # normals and the thickness comes out 0.4 % above V / A (measured).
    thickness = np.linalg.norm(slab_vertices[: len(cap.vertices)] - slab_vertices[len(cap.vertices):], axis=1)
    assert np.ptp(thickness) < 1e-12
    assert thickness[0] == pytest.approx(volume / cap.area, rel=0.01)


def test_slab_of_a_closed_surface_is_two_nested_shells():
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=10.0)
    vertices, faces = constant_thickness_slab(sphere.vertices, sphere.faces, 1.0, "front")
    check = check_mesh(vertices, faces)
    assert check.problems() == [] and len(faces) == 2 * len(sphere.faces)
    outer = sphere.copy()
    outer.vertices = vertices[: len(sphere.vertices)]
    assert check.volume == pytest.approx(outer.volume - sphere.volume, rel=1e-12)


# --- raises ------------------------------------------------------------------------


def test_open_surface_is_refused():
    vertices, faces = grid_plate(10.0, 10.0, 2, 2)
    with pytest.raises(MeshError, match="not closed"):
        linear_elastic_compliance(vertices, faces, fixed=_clamped_root, loads=(TIP, TIP),
                                  youngs_modulus=YOUNGS_MODULUS, poisson_ratio=POISSON_RATIO)


@pytest.mark.parametrize("fixed, message", [
    (lambda points: points[:, 0] < -1.0, "supports are missing: fixed"),
    ((np.array([[50.0, 0.0, 20.0]]), 1.0), "supports are missing: no node .* radius 1 mm"),
])
def test_no_fixed_nodes_is_refused(coarse_beam, fixed, message):
    with pytest.raises(ValueError, match=message):
        _solve(coarse_beam, fixed=fixed)


def test_supports_on_one_line_are_refused(box_cast):
    grid = box_cast((LENGTH, WIDTH, HEIGHT), (10, 2, 2), centre=(LENGTH / 2.0, 0.0, 0.0))
    corner_edge = lambda points: (points[:, 1] > WIDTH / 2 - 1e-9) & (points[:, 2] > HEIGHT / 2 - 1e-9)  # noqa: E731
    with pytest.raises(ValueError, match="hold 21 nodes on one line"):
        _solve(grid, fixed=corner_edge)


def test_a_free_piece_is_refused(coarse_beam):
    twice = np.concatenate([coarse_beam.vertices, coarse_beam.vertices + (0.0, 30.0, 0.0)])
    tets = np.concatenate([coarse_beam.tets, coarse_beam.tets + len(coarse_beam.vertices)])
    with pytest.raises(ValueError, match="supports are missing on 1 of the solid's 2 pieces"):
        solve_compliance(twice, tets, fixed=lambda points: _clamped_root(points) & (points[:, 1] < 15.0),
                         loads=(TIP, np.array([[0.0, 0.0, -FORCE]])), youngs_modulus=YOUNGS_MODULUS,
                         poisson_ratio=POISSON_RATIO, load_radius=4.0)


@needs_cholespy
def test_cholmod_and_superlu_give_the_same_displacements(coarse_beam):
    # Both factor the same condensed system exactly; the residual check allows 1e-6.
    superlu, cholmod = _solve(coarse_beam), _solve(coarse_beam, solver="cholmod")
    assert cholmod.compliance == pytest.approx(superlu.compliance, rel=1e-9)
    scale = np.abs(superlu.load_displacements).max()
    np.testing.assert_allclose(cholmod.load_displacements, superlu.load_displacements, rtol=0, atol=1e-9 * scale)


def test_cholmod_without_its_extra_says_how_to_install_it(coarse_beam, monkeypatch):
    monkeypatch.setitem(sys.modules, "cholespy", None)  # makes `import cholespy` raise ImportError
    with pytest.raises(ImportError, match=r"fabkernel\[fea-large\]"):
        _solve(coarse_beam, solver="cholmod")


@pytest.mark.parametrize("overrides, message", [
    ({"solver": "umfpack"}, "solver"),
    ({"youngs_modulus": 0.0}, "youngs_modulus"),
    ({"poisson_ratio": 0.5}, "poisson_ratio"),
    ({"order": 3}, "order"),
    ({"load_radius": -1.0}, "load_radius"),
    ({"points": np.array([[LENGTH + 10.0, 0.0, 0.0]])}, "more than load_radius"),
    ({"forces": ((0.0, 0.0, 0.0),)}, "all zero"),
    ({"forces": ((0.0, 0.0, 1.0), (0.0, 0.0, 1.0))}, "load forces"),
    ({"fixed": (np.zeros((1, 3)), 0.0)}, "support radius"),
    ({"fixed": lambda points: points[:, 0]}, "boolean array"),
])
def test_bad_arguments_are_refused(coarse_beam, overrides, message):
    with pytest.raises(ValueError, match=message):
        _solve(coarse_beam, **overrides)


@pytest.mark.parametrize("arguments, message", [
    ({"volume": 0.0}, "volume"),
    ({"side": "middle"}, "side"),
    ({"faces": np.array([[0, 1, 2], [0, 1, 3], [0, 1, 4]])}, "not manifold"),
    ({"faces": np.array([[0, 1, 2], [0, 1, 3]])}, "inconsistently oriented"),
])
def test_bad_slab_arguments_are_refused(arguments, message):
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]], dtype=float)
    faces = arguments.get("faces", np.array([[0, 1, 2], [1, 0, 3]]))
    with pytest.raises(ValueError, match=message):
        equal_volume_slab(vertices, faces, arguments.get("volume", 1.0), arguments.get("side", "both"))


def test_a_vertex_in_no_tetrahedron_changes_nothing(coarse_beam):
    padded = np.concatenate([coarse_beam.vertices, [[500.0, 500.0, 500.0]]])
    result = solve_compliance(padded, coarse_beam.tets, fixed=_clamped_root,
                              loads=(TIP, np.array([[0.0, 0.0, -FORCE]])), youngs_modulus=YOUNGS_MODULUS,
                              poisson_ratio=POISSON_RATIO, load_radius=4.0)
    assert result.compliance == pytest.approx(_solve(coarse_beam).compliance, rel=1e-12)


def test_a_flat_tetrahedron_is_a_geometry_error(coarse_beam):
    face = coarse_beam.boundary_faces[0]
    flat_apex = coarse_beam.vertices[face].mean(axis=0)  # in the face's plane: zero volume
    vertices = np.concatenate([coarse_beam.vertices, [flat_apex]])
    tets = np.concatenate([coarse_beam.tets, [[*face, len(coarse_beam.vertices)]]])
    with pytest.raises(GeometryError, match="1 of the .* tetrahedra are flat"):
        solve_compliance(vertices, tets, fixed=_clamped_root, loads=(TIP, np.array([[0.0, 0.0, -FORCE]])),
                         youngs_modulus=YOUNGS_MODULUS, poisson_ratio=POISSON_RATIO, load_radius=4.0)


def test_supports_by_points_and_radius_select_like_a_predicate(coarse_beam):
    # A ball of radius 1000.03 mm centred 1000 mm behind the root takes in the
    # whole root face (its corners bulge 0.025 mm) and nothing else.
    by_ball = _solve(coarse_beam, fixed=(np.array([[-1000.0, 0.0, 0.0]]), 1000.03))
    by_predicate = _solve(coarse_beam)
    assert by_ball.fixed_node_count == by_predicate.fixed_node_count
    assert by_ball.compliance == pytest.approx(by_predicate.compliance, rel=1e-12)


# --- the plain shell meshed as prisms ----------------------------------------------


def test_subdivision_keeps_the_surface_and_reaches_the_edge_length():
    sphere = trimesh.creation.icosphere(subdivisions=1, radius=10.0)
    vertices, faces = subdivided_surface(sphere.vertices, sphere.faces, 1.0)
    edges = np.linalg.norm(vertices[faces] - vertices[np.roll(faces, 1, axis=1)], axis=2)
    assert 0.75 <= edges.mean() <= 1.5
    assert len(faces) == len(sphere.faces) * 4 ** round(np.log(len(faces) / len(sphere.faces)) / np.log(4))
    assert check_mesh(vertices, faces).problems() == []  # still closed: the midpoints are shared
    area = 0.5 * np.linalg.norm(np.cross(vertices[faces[:, 1]] - vertices[faces[:, 0]],
                                         vertices[faces[:, 2]] - vertices[faces[:, 0]]), axis=1).sum()
    assert area == pytest.approx(sphere.area, rel=1e-12)  # the new vertices lie on the old triangles


def test_slab_tets_of_a_flat_plate_are_conforming_with_the_closed_form_volume():
    vertices, faces = grid_plate(20.0, 10.0, 4, 2)
    front = vertices + np.array([0.0, 0.0, 0.9])
    tet_vertices, tets = slab_tets(front, vertices, faces, layers=3)
    assert len(tets) == 3 * 3 * len(faces)
    corners = tet_vertices[tets]
    volumes = np.abs(np.linalg.det(corners[:, 1:] - corners[:, :1])) / 6.0
    assert volumes.min() > 0 and volumes.sum() == pytest.approx(20.0 * 10.0 * 0.9, rel=1e-12)
    # Conforming: every inner triangle is shared by two tetrahedra, so the boundary is the slab's own
    # surface (two faces, the side walls' quads as two triangles per layer), closed.
    boundary_faces, _ = boundary_of(tets)
    walls = 2 * 3 * 2 * (4 + 2)
    assert len(boundary_faces) == 2 * len(faces) + walls
    assert check_mesh(tet_vertices, boundary_faces).boundary_edges == 0


def test_beam_meshed_as_prisms_bends_like_euler_bernoulli():
    vertices, faces = grid_plate(LENGTH, WIDTH, 40, 4)
    vertices = vertices - np.array([0.0, WIDTH / 2.0, 0.0])
    tet_vertices, tets = slab_tets(vertices + np.array([0.0, 0.0, HEIGHT / 2.0]),
                                   vertices - np.array([0.0, 0.0, HEIGHT / 2.0]), faces, layers=4)
    result = solve_compliance(tet_vertices, tets, fixed=_clamped_root, loads=(TIP, np.array([[0.0, 0.0, -FORCE]])),
                              youngs_modulus=YOUNGS_MODULUS, poisson_ratio=POISSON_RATIO, load_radius=4.0)
    euler_bernoulli = FORCE * LENGTH**3 / (3.0 * YOUNGS_MODULUS * SECOND_MOMENT)
    assert result.compliance / FORCE == pytest.approx(euler_bernoulli, rel=0.02)


def test_plain_shell_of_a_strip_holds_the_volume_and_bends_between_beam_and_plate():
    """The strip of the beam-and-plate test, meshed as prisms: the same closed-form bounds."""
    length, width, thickness = 40.0, 10.0, 1.0
    result = plain_shell_compliance(
        *grid_plate(length, width, 8, 2), volume=length * width * thickness, edge_length=1.0,
        fixed=lambda points: points[:, 0] < 0.01,
        loads=(np.array([[length, width / 2.0, 0.0]]), np.array([[0.0, 0.0, -1.0]])),
        youngs_modulus=YOUNGS_MODULUS, poisson_ratio=POISSON_RATIO, load_radius=0.5,
    )
    assert result.volume == pytest.approx(length * width * thickness, rel=1e-9)
    assert result.edge_length == 1.0 and result.seconds["mesh"] > 0
    beam = length**3 / (3.0 * YOUNGS_MODULUS * width * thickness**3 / 12.0)
    assert beam * (1.0 - POISSON_RATIO**2) < -result.load_displacements[0, 2] < 1.02 * beam


def test_slab_tets_of_a_curved_cap_match_the_volume():
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=20.0)
    cap = sphere.submesh([np.flatnonzero(sphere.triangles_center[:, 2] > 5.0)], append=True)
    vertices, tets = equal_volume_slab_tets(cap.vertices, cap.faces, 300.0, 2.0, side="front")
    corners = vertices[tets]
    volumes = np.linalg.det(corners[:, 1:] - corners[:, :1]) / 6.0
    assert np.abs(volumes).min() > 0.1 * np.abs(volumes).mean()  # none flat
    # The side walls' quads are cut otherwise than the slab surface cuts them: a hair of volume.
    assert np.abs(volumes).sum() == pytest.approx(300.0, rel=1e-4)
