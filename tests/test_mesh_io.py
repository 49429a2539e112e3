"""Mesh intake: formats, merging, validation errors that name the defect, repair on request."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from kernel.mesh_io import MESH_SUFFIXES, MeshError, check_mesh, read_mesh

MESHES = Path(__file__).resolve().parents[2] / "shared" / "meshes"
needs_meshes = pytest.mark.skipif(not MESHES.is_dir(), reason="../shared/meshes is not beside the checkout")

# (file, merged vertices, faces) from ../shared/meshes/README.md
CLOSED_MESHES = [
    ("fish/fish.obj", 10786, 21568),
    ("fish/fish_low_resolution.obj", 945, 1886),
    ("goathead/goathead.obj", 2763, 5522),
    ("hand/hand_closed.obj", 7993, 15982),
    ("koala/koala_low_resolution.obj", 3560, 7116),
    ("penguin/penguin.obj", 3362, 6720),
    ("sphere/sphere.obj", 642, 1280),
    ("spot/spot.obj", 11533, 23062),
    ("spot/spot_low_resolution.obj", 829, 1654),
    ("torus/torus.obj", 2304, 4608),
    ("wingnut/wingnut.obj", 3047, 6090),
]


@needs_meshes
@pytest.mark.parametrize("name, vertex_count, face_count", CLOSED_MESHES, ids=[name for name, _, _ in CLOSED_MESHES])
def test_real_meshes_merge_to_the_published_counts_and_validate(name, vertex_count, face_count):
    mesh = read_mesh(MESHES / name)
    assert (len(mesh.vertices), len(mesh.faces)) == (vertex_count, face_count)
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0
    assert mesh.euler_number == (0 if "torus" in name else 2)


@needs_meshes
def test_open_hand_is_refused_with_its_boundary_edge_count():
    with pytest.raises(MeshError, match=r"hand_lowres.obj: not closed: \d+ boundary edges"):
        read_mesh(MESHES / "hand" / "hand_lowres.obj")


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
