"""Mesh intake: formats, merging, validation errors that name the defect, repair on request."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh
from test_hole_fill import RADIUS, RING_DEGREES, capped_sphere

from kernel.mesh.io import MESH_SUFFIXES, MeshError, check_mesh, read_mesh

# (file, merged vertices, faces) from ../shared/meshes/README.md; of spot and fish, the
# low-resolution files shipped in tests/data (their texture seams split vertices, so merging is tested)
CLOSED_MESHES = [
    ("fish/fish_low_resolution.obj", 945, 1886),
    ("goathead/goathead.obj", 2763, 5522),
    ("hand/hand_closed.obj", 7993, 15982),
    ("koala/koala_low_resolution.obj", 3560, 7116),
    ("penguin/penguin.obj", 3362, 6720),
    ("sphere/sphere.obj", 642, 1280),
    ("spot/spot_low_resolution.obj", 829, 1654),
    ("torus/torus.obj", 2304, 4608),
    ("wingnut/wingnut.obj", 3047, 6090),
]


@pytest.mark.parametrize("name, vertex_count, face_count", CLOSED_MESHES, ids=[name for name, _, _ in CLOSED_MESHES])
def test_real_meshes_merge_to_the_published_counts_and_validate(name, vertex_count, face_count, shared_mesh):
    mesh = read_mesh(shared_mesh(*name.split("/")))
    assert (len(mesh.vertices), len(mesh.faces)) == (vertex_count, face_count)
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0
    assert mesh.euler_number == (0 if "torus" in name else 2)


def test_open_hand_is_refused_with_its_boundary_edge_count(shared_mesh):
    path = shared_mesh("hand", "hand_lowres.obj")
    with pytest.raises(MeshError, match=r"hand_lowres.obj: not closed: \d+ boundary edges"):
        read_mesh(path)


def _write(mesh: trimesh.Trimesh, path: Path) -> Path:
    mesh.export(path)
    return path


@pytest.mark.parametrize("suffix", MESH_SUFFIXES)
def test_every_format_reads_a_box_with_its_volume(tmp_path, suffix):
    box = trimesh.creation.box(extents=(2.0, 3.0, 4.0))
    mesh = read_mesh(_write(box, tmp_path / f"box{suffix}"))
    assert mesh.volume == pytest.approx(24.0, rel=1e-6)
    assert len(mesh.vertices) == 8


def test_split_seams_are_merged(tmp_path):
    box = trimesh.creation.box()
    unshared = trimesh.Trimesh(box.vertices[box.faces].reshape(-1, 3), np.arange(36).reshape(-1, 3), process=False)
    path = tmp_path / "seams.obj"
    unshared.export(path)
    assert len(read_mesh(path).vertices) == 8


def test_inverted_mesh_is_refused_and_repaired_on_request(tmp_path):
    box = trimesh.creation.box()
    inverted = trimesh.Trimesh(box.vertices, box.faces[:, ::-1], process=False)
    path = _write(inverted, tmp_path / "inverted.stl")
    with pytest.raises(MeshError, match="inverted: enclosed volume -1 is not positive"):
        read_mesh(path)
    assert read_mesh(path, repair=True).volume == pytest.approx(1.0)


def test_inconsistent_winding_is_refused_and_repaired_on_request(tmp_path):
    box = trimesh.creation.box()
    faces = box.faces.copy()
    faces[0] = faces[0, ::-1]
    path = _write(trimesh.Trimesh(box.vertices, faces, process=False), tmp_path / "flipped.ply")
    with pytest.raises(MeshError, match="inconsistently oriented: 3 edges"):
        read_mesh(path)
    assert read_mesh(path, repair=True).is_winding_consistent


def test_non_manifold_mesh_counts_its_edges(tmp_path):
    first = trimesh.creation.box()
    second = trimesh.creation.box()
    second.apply_translation((1.0, 1.0, 0.0))  # shares one vertical edge with the first
    path = _write(trimesh.util.concatenate([first, second]), tmp_path / "edge.off")
    with pytest.raises(MeshError, match="not manifold: 1 edges shared by more than two faces"):
        read_mesh(path)


def test_a_small_hole_is_filled_only_on_request(tmp_path):
    box = trimesh.creation.box()
    path = _write(trimesh.Trimesh(box.vertices, box.faces[1:], process=False), tmp_path / "hole.obj")
    with pytest.raises(MeshError, match="not closed: 3 boundary edges"):
        read_mesh(path)
    assert read_mesh(path, repair=True).is_watertight


def test_nan_coordinates_are_refused(tmp_path):
    path = tmp_path / "nan.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv nan 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 2 3 4\nf 1 3 4\n")
    with pytest.raises(MeshError, match="1 vertices have NaN or infinite coordinates"):
        read_mesh(path)


@pytest.mark.parametrize(
    "name, content, message",
    [("empty.obj", "", "the file is empty"), ("points.xyz", "0 0 0\n", "unknown format '.xyz'"), ("junk.stl", "solid x\nbroken", "junk.stl")],
)
def test_unreadable_files_are_refused(tmp_path, name, content, message):
    path = tmp_path / name
    path.write_text(content)
    with pytest.raises(MeshError, match=message):
        read_mesh(path)


def test_missing_file_is_refused(tmp_path):
    with pytest.raises(MeshError, match="no such file"):
        read_mesh(tmp_path / "absent.obj")


def test_degenerate_faces_are_counted():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0]], dtype=float)
    check = check_mesh(vertices, np.array([[0, 1, 2], [0, 1, 3], [0, 0, 3]]))
    assert check.degenerate_faces == 2


# --- self-intersections, and repairs that say what they changed


def _two_cubes(tmp_path, shift=(10.0, 10.0, 10.0)) -> Path:
    first, second = trimesh.creation.box(extents=(20, 20, 20)), trimesh.creation.box(extents=(20, 20, 20))
    second.apply_translation(shift)
    return _write(trimesh.util.concatenate([first, second]), tmp_path / "two_cubes.stl")


def test_self_intersecting_mesh_is_refused_only_when_asked(tmp_path):
    path = _two_cubes(tmp_path)
    assert read_mesh(path).volume == pytest.approx(16000.0)  # the overlap counted twice: why it must be refused
    with pytest.raises(MeshError, match=r"self-intersects: \d+ pairs of faces cross.*--repair joins its 2 overlapping parts"):
        read_mesh(path, refuse_self_intersections=True, repair_option="--repair")
    with pytest.raises(MeshError, match="repair=True joins"):
        read_mesh(path, refuse_self_intersections=True)


def test_repair_joins_overlapping_closed_parts_and_says_so(tmp_path):
    mesh = read_mesh(_two_cubes(tmp_path), repair=True, refuse_self_intersections=True)
    assert mesh.volume == pytest.approx(2 * 8000.0 - 1000.0)
    assert mesh.is_watertight and len(mesh.split(only_watertight=False)) == 1
    assert any("joined 2 overlapping closed parts" in change and "16000 -> 15000" in change for change in mesh.metadata["repairs"])


def test_one_surface_folded_through_itself_is_refused_even_with_repair(tmp_path):
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=10.0)
    top = int(np.argmax(sphere.vertices[:, 2]))
    sphere.vertices[top] = (0.7, 0.3, -15.0)  # through the bottom
    path = _write(sphere, tmp_path / "folded.stl")
    with pytest.raises(MeshError, match="self-intersects.*can't fix it: .*one connected surface"):
        read_mesh(path, repair=True, refuse_self_intersections=True, repair_option="--repair")


def test_the_repair_hint_names_the_callers_option(tmp_path):
    box = trimesh.creation.box()
    box.invert()
    path = _write(box, tmp_path / "inverted.stl")
    with pytest.raises(MeshError, match=r"\(--repair fixes orientation") as caught:
        read_mesh(path, repair_option="--repair")
    assert "repair=True" not in str(caught.value)
    repaired = read_mesh(path, repair=True)
    assert repaired.metadata["repairs"] == ["turned the faces outward: volume -1 -> 1 mm^3"]


def test_repair_keeps_a_sliver_whose_removal_would_open_a_closed_mesh(tmp_path):
    """A closed mesh with a zero-area face whose hole fill_holes can't close: repair keeps it and says so."""
    from kernel.mesh.io import repaired

    box = trimesh.creation.box(extents=(10, 10, 10)).subdivide()
    corners = box.vertices[box.faces[0]]
    # A needle face: move one corner onto the middle of the opposite edge (zero area, still closed).
    box.vertices[box.faces[0][0]] = 0.5 * (corners[1] + corners[2])
    mesh = trimesh.Trimesh(box.vertices, box.faces, process=False)
    before = check_mesh(mesh.vertices, mesh.faces)
    assert before.boundary_edges == 0 and before.degenerate_faces >= 1
    fixed = repaired(mesh)
    after = check_mesh(fixed.vertices, fixed.faces)
    assert after.boundary_edges == 0  # repair never opens a closed mesh
    changes = " ".join(fixed.metadata["repairs"])
    assert ("kept" in changes and "would open the mesh" in changes) or "dropped" in changes


# --- scans: near-coincident vertices and holes up to a boundary length


def _capped_sphere_file(tmp_path) -> tuple[Path, trimesh.Trimesh]:
    """A 20-segment UV sphere of radius 10 mm with the cap above 37.9 degrees cut off (a 20-edge hole, 38.4 mm)."""

    sphere, faces = capped_sphere(4)
    return _write(trimesh.Trimesh(sphere.vertices, faces), tmp_path / "capped.stl"), sphere


def _limit_and_size(path: Path) -> tuple[float, str]:
    """The default hole limit (25 % of the diagonal, mm) and the size sentence of the mesh in ``path``."""
    extent = np.ptp(trimesh.load(path).vertices, axis=0)
    return 0.25 * float(np.linalg.norm(extent)), f"the part is {extent[0]:.4g} x {extent[1]:.4g} x {extent[2]:.4g} mm"


def test_repair_fills_a_20_edge_hole_and_says_how(tmp_path):
    path, sphere = _capped_sphere_file(tmp_path)
    limit, size = _limit_and_size(path)
    with pytest.raises(MeshError, match=rf"not closed: 20 boundary edges \(repair=True .*fills holes whose boundary is "
                                        rf"up to {limit:.4g} mm long; {size}\)"):
        read_mesh(path)
    mesh = read_mesh(path, repair=True, max_hole=40.0, refuse_self_intersections=True)
    assert mesh.is_watertight and mesh.is_winding_consistent
    assert mesh.volume == pytest.approx(sphere.volume, rel=0.01)  # test_hole_fill: a flat fill loses 3.2 %
    added = len(mesh.faces) - len(capped_sphere(4)[1])
    [said] = [change for change in mesh.metadata["repairs"] if change.startswith("filled")]
    assert said == f"filled 1 hole of 20 edges (boundary 38.4 mm) with {added} triangles"


def test_a_hole_over_the_limit_is_refused_with_its_length_the_limit_and_the_option(tmp_path):
    path, _ = _capped_sphere_file(tmp_path)
    limit, size = _limit_and_size(path)
    with pytest.raises(MeshError) as caught:
        read_mesh(path, repair=True, repair_option="--repair", max_hole_option="--max-hole")
    message = str(caught.value)
    chords = 20 * 2 * RADIUS * np.sin(np.radians(4 * RING_DEGREES)) * np.sin(np.pi / 20)  # 38.43 mm
    assert f"capped.stl: not closed: 1 hole(s) longer than the repair fills; the longest has 20 edges and a boundary " \
           f"{chords:.4g} mm long, over the {limit:.4g} mm limit" in message
    assert "set --max-hole to 39 mm" in message and size in message
    assert "repair=True" not in message
    assert "repair=True" not in message
    with pytest.raises(ValueError, match=r"max_hole = -1\.0: must be a positive length in mm"):
        read_mesh(path, repair=True, max_hole=-1.0)


def test_repair_merges_a_crack_of_near_coincident_vertices(tmp_path):
    """A sphere cut along its equator, the upper half's equator vertices moved by 1e-7 of the diagonal (a scan's crack)."""
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=10.0)
    sphere.vertices[:, 2] = np.where(np.abs(sphere.vertices[:, 2]) < 1.0, 0.0, sphere.vertices[:, 2])  # an equator at z = 0
    sphere = trimesh.Trimesh(sphere.vertices, sphere.faces[sphere.nondegenerate_faces()], process=True)
    equator = np.flatnonzero(sphere.vertices[:, 2] == 0.0)
    upper = sphere.vertices[sphere.faces].mean(axis=1)[:, 2] > 0
    copies = len(sphere.vertices) + np.arange(len(equator))
    remap = np.arange(len(sphere.vertices))
    remap[equator] = copies
    faces = sphere.faces.copy()
    faces[upper] = remap[faces[upper]]
    diagonal = float(np.linalg.norm(np.ptp(sphere.vertices, axis=0)))
    vertices = np.vstack([sphere.vertices, sphere.vertices[equator] + [1e-7 * diagonal, 0.0, 0.0]])
    path = tmp_path / "cracked.obj"
    trimesh.Trimesh(vertices, faces, process=False).export(path)
    open_edges = check_mesh(vertices, faces).boundary_edges
    assert open_edges >= 2 * len(equator)
    with pytest.raises(MeshError, match=f"not closed: {open_edges} boundary edges"):
        read_mesh(path)
    mesh = read_mesh(path, repair=True)
    assert mesh.is_watertight and len(mesh.vertices) == len(sphere.vertices)
    assert mesh.volume == pytest.approx(sphere.volume, rel=1e-9)
    assert mesh.metadata["repairs"][0].startswith(f"merged {len(equator)} near-coincident vertices (closer than")


def test_repair_closes_a_hole_in_spot_without_crossings_closer_than_a_flat_fill(shared_mesh):
    """Spot (tests/data) without the 4-ring around its highest vertex: a 19-edge hole, 1.68 mm, over the
    default limit (0.665 mm: the low-resolution Spot's edges are long), filled with ``max_hole``."""
    from test_hole_fill import _flat_fill_volume

    from kernel.mesh.hole_fill import holes
    from kernel.mesh.io import repaired
    from kernel.mesh.self_intersection import self_intersections

    spot = read_mesh(shared_mesh("spot", "spot_low_resolution.obj"))
    ring = np.array([int(np.argmax(spot.vertices[:, 2]))])
    for _ in range(3):
        ring = np.unique(spot.faces[np.isin(spot.faces, ring).any(axis=1)])
    opened = trimesh.Trimesh(spot.vertices, spot.faces[~np.isin(spot.faces, ring).any(axis=1)], process=False)
    [hole] = holes(opened.vertices, opened.faces)
    with pytest.raises(MeshError, match=f"the longest has 19 edges and a boundary {hole.length:.4g} mm long"):
        repaired(opened, name="spot")
    fixed = repaired(opened, max_hole=2.0, name="spot")
    assert check_mesh(fixed.vertices, fixed.faces).problems() == []
    assert len(self_intersections(fixed.vertices, fixed.faces)) == 0
    flat = _flat_fill_volume(opened.vertices, opened.faces, hole.vertices)
    assert abs(fixed.volume - spot.volume) < 0.5 * abs(flat - spot.volume)  # measured: 0.38
    assert any(change.startswith("filled 1 hole of 19 edges (boundary 1.68 mm)") for change in fixed.metadata["repairs"])
