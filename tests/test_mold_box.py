"""The two-piece mold capability end to end, through its façade :mod:`kernel.mold_box` only.

A capsule (512 triangles, 36 mm long) built in code: analysed, molded at its
searched plane, checked by an independent translation test with manifold3d,
and written; then molded from a given state and a given plane.
"""

from __future__ import annotations

import manifold3d
import numpy as np
import pytest
import trimesh

from kernel import mold_box

VOLUME_TOLERANCE = 1e-9
"""Relative: the cavity is the cast itself (no shrinkage, no offset), moved into the
mold's frame and back, so its volume agrees to rounding."""

CLEAR_VOLUME_MM3 = 1e-6
"""mm^3: an intersection this small is a shared face, not shared material."""


@pytest.fixture(scope="module")
def capsule() -> trimesh.Trimesh:
    mesh = trimesh.creation.capsule(height=20.0, radius=8.0, count=[16, 16])
    assert mesh.is_watertight and mesh.volume > 0
    return mesh


@pytest.fixture(scope="module")
def proven(capsule):
    reports = []
    result = mold_box.make_mold(capsule.vertices, capsule.faces, mold_box.MoldBox(), progress=lambda *report: reports.append(report))
    return result, reports


def _solid(vertices, faces) -> manifold3d.Manifold:
    mesh = manifold3d.Mesh(np.asarray(vertices, dtype=np.float32), np.asarray(faces, dtype=np.uint32))
    solid = manifold3d.Manifold(mesh)
    assert solid.status() == manifold3d.Error.NoError
    return solid


def _watertight(solid: manifold3d.Manifold) -> bool:
    mesh = solid.to_mesh()
    return trimesh.Trimesh(np.asarray(mesh.vert_properties)[:, :3], np.asarray(mesh.tri_verts), process=True).is_watertight


def test_the_facade_names_what_it_exports():
    assert "make_mold" in mold_box.__all__ and "ProvenMold" in mold_box.__all__
    for name in mold_box.__all__:
        assert getattr(mold_box, name) is not None


def test_analyze_finds_a_castable_plane(capsule):
    result, report = mold_box.analyze(capsule.vertices, capsule.faces)
    assert isinstance(result, mold_box.SearchResult)
    assert report["castable"] and result.energy == pytest.approx(0.0, abs=1e-9)
    assert mold_box.is_castable(result.state)
    assert report["castable_directions"]


def test_make_mold_searches_builds_and_proves(proven, capsule):
    result, reports = proven
    assert isinstance(result, mold_box.ProvenMold)
    assert result.search is not None and result.search.energy == pytest.approx(0.0, abs=1e-9)
    assert result.snapped == 0
    mold = result.mold
    assert _watertight(mold.half_1) and _watertight(mold.half_2)
    cavities = sum(cavity.volume() for cavity in mold.cavities)
    assert cavities == pytest.approx(capsule.volume, rel=VOLUME_TOLERANCE)
    assert set(result.traces) == {"half_1_off_casting", "half_2_off_casting", "half_1_off_half_2", "half_2_off_half_1"}
    assert all(trace.clear for trace in result.traces.values())
    done = [report[0] for report in reports]
    assert done == sorted(done) and reports[-1][:2] == (100, 100)


def test_each_half_slides_off_the_cast(proven, capsule):
    """Independent of the sweep proof: each half moved along its removal direction, at
    samples up to past the cast's size, never shares material with the cast; moved the
    wrong way it does."""
    mold = proven[0].mold
    cast = _solid(capsule.vertices, capsule.faces)
    size = float(np.linalg.norm(np.ptp(capsule.vertices, axis=0)))
    distances = [0.01, 0.1, *np.linspace(0.5, 1.5 * size, 24)]
    for half, direction in ((mold.half_1, mold.state.direction_1), (mold.half_2, mold.state.direction_2)):
        for distance in distances:
            assert (half.translate(tuple(direction * distance)) ^ cast).volume() <= CLEAR_VOLUME_MM3
        assert (half.translate(tuple(-direction * 1.0)) ^ cast).volume() > 1.0  # the wrong way: the cast is in it


def test_write_mold_writes_the_files_mold_files_names(proven, tmp_path):
    result = proven[0]
    report = mold_box.mold_report(result.mold, result.traces)
    written = mold_box.write_mold(result.mold, tmp_path / "mold", "capsule", report)
    assert written == mold_box.mold_files(tmp_path / "mold", "capsule")
    assert all(path.is_file() and path.stat().st_size > 0 for path in written)


def test_make_mold_from_a_given_state(proven, capsule):
    state = proven[0].mold.state
    again = mold_box.make_mold(None, None, mold_box.MoldBox(keys=0, slits=0), state=state)
    assert again.search is None and again.snapped == 0
    assert all(trace.clear for trace in again.traces.values())
    assert sum(cavity.volume() for cavity in again.mold.cavities) == pytest.approx(capsule.volume, rel=VOLUME_TOLERANCE)


def test_make_mold_snaps_onto_a_given_plane(capsule):
    vertices = np.array(capsule.vertices)
    on_plane = np.flatnonzero(np.abs(vertices[:, 0]) < 1e-9)  # the capsule's seam and poles, on x = 0 to rounding
    assert len(on_plane)
    vertices[on_plane, 0] = 1e-12
    result = mold_box.make_mold(vertices, capsule.faces, mold_box.MoldBox(keys=0, slits=0), plane=(1.0, 0.0, 0.0, 0.0))
    assert result.snapped == len(on_plane)
    assert np.allclose(result.mold.state.plane_normal, (1.0, 0.0, 0.0)) and result.mold.state.plane_offset == 0.0
    assert all(trace.clear for trace in result.traces.values())


def test_make_mold_refuses_a_state_and_a_plane_before_any_work(proven):
    state = proven[0].mold.state
    with pytest.raises(ValueError, match="state and plane"):
        mold_box.make_mold(None, None, state=state, plane=(0.0, 0.0, 1.0, 0.0))
