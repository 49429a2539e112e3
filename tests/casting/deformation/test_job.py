"""From a closed mesh to a castable one, with the real tetrahedral mesher, and the CLI around it.

fTetWild's tetrahedra differ from run to run (threads and floating-point
order), and so does the deformed shape: on the tilted bar the result is
castable at tau = 0.02 in most runs, not all. These tests assert what must
hold in every run: the report tells the truth (castable exactly when the
independent per-face check passes, exit status 0 exactly then), nothing is
lost (the best result is written either way), and no mold is written that
doesn't open. The deterministic behaviour of the deformation is tested on
structured tetrahedra in tests/casting/deformation/test_deform.py.
"""

from __future__ import annotations

import json

import manifold3d
import pytest
import trimesh

from kernel.casting.analysis.castability import CASTABLE_ENERGY_RATIO, CastState, castability_energy, castable_energy_limit
from kernel.casting.deformation.job import deform_to_castable
from kernel.casting.deformation.settings import DeformSettings
from kernel.cli.app import main
from kernel.mesh.distance import relative_hausdorff
from kernel.mesh.io import check_mesh, read_mesh
from kernel.mesh.manifold import to_arrays
from kernel.mesh.self_intersection import self_intersections

PLANE = (0.0, 0.0, 1.0, 0.0)


def _tilted_bar():
    """A 40 x 8 x 8 mm bar turned 30 degrees about y, centred on the plane z = 0."""
    return to_arrays(manifold3d.Manifold.cube((40.0, 8.0, 8.0), True).rotate((0.0, 30.0, 0.0)))


@pytest.fixture(scope="module")
def bar_job():
    vertices, faces = _tilted_bar()
    return deform_to_castable(vertices, faces, PLANE, settings=DeformSettings(max_runs=60))


def test_the_tilted_bar_job_reports_the_truth(bar_job):
    vertices, faces = _tilted_bar()
    assert castability_energy(CastState(vertices, faces, (0, 0, 1), 0.0, (0, 0, 1), (0, 0, -1))) > 1.0
    result = bar_job.deformation
    assert result.state.tolerance == 0.02
    assert result.state.plane_offset == 0.0 and result.state.plane_normal.tolist() == [0.0, 0.0, 1.0]
    area = trimesh.Trimesh(result.state.vertices, result.state.faces, process=False).area
    independent = castability_energy(result.state) <= CASTABLE_ENERGY_RATIO * area  # the stated tolerance at tau = 0.02
    assert result.castable == (independent and len(self_intersections(result.state.vertices, result.state.faces)) == 0)
    assert result.energy < 1e-2 * castability_energy(CastState(vertices, faces, (0, 0, 1), 0.0, (0, 0, 1), (0, 0, -1)))
    # The figures are what they say: recomputed here from the meshes. (Their size varies
    # with fTetWild's tetrahedra, from -1 % to -15 % in volume; the bound is a sanity one.)
    volume = check_mesh(result.state.vertices, result.state.faces).volume / check_mesh(vertices, faces).volume - 1.0
    assert bar_job.volume_change == pytest.approx(volume, abs=1e-12) and abs(volume) < 0.5
    assert bar_job.relative_hausdorff == pytest.approx(relative_hausdorff(vertices, faces, result.state.vertices, result.state.faces), rel=1e-9)
    assert 0 < bar_job.relative_hausdorff < 0.5
    report = bar_job.report()
    assert report["castable"] == result.castable and report["runs"] == result.runs
    assert len(report["castability_energy_by_run"]) == result.runs + 1


def test_castable_command_writes_mesh_report_and_picture(tmp_path, capsys):
    vertices, faces = _tilted_bar()
    source = tmp_path / "bar.stl"
    trimesh.Trimesh(vertices, faces).export(source)
    out = tmp_path / "bar_castable.obj"
    status = main(["castable", str(source), "-o", str(out), "--plane", "0,0,1,0", "--max-runs", "60"])
    report = json.loads((tmp_path / "bar_castable_castable.json").read_text())
    assert status == (0 if report["castable"] else 1)
    assert capsys.readouterr().out.startswith("castable: energy " if report["castable"] else "NOT castable (best result written): energy ")
    assert (tmp_path / "bar_castable_displacement.png").stat().st_size > 0
    result = read_mesh(out)  # written either way, closed and manifold
    state = CastState(result.vertices, result.faces, (0, 0, 1), 0.0, report["direction_1"], report["direction_2"], report["tolerance"])
    if report["castable"]:
        assert castability_energy(state) <= castable_energy_limit(state)


def test_mold_with_deform_writes_only_molds_that_open(tmp_path, capsys):
    vertices, faces = _tilted_bar()
    source = tmp_path / "bar.stl"
    trimesh.Trimesh(vertices, faces).export(source)
    out = tmp_path / "mold"
    # The best directions run along the bar: keys would lock, so none.
    status = main(["mold", str(source), "--plane", "0,0,1,0", "--deform", "--max-runs", "60", "-o", str(out), "--keys", "0"])
    if status == 0:
        report = json.loads((out / "bar_mold.json").read_text())
        assert report["deformation"]["castable"] and all(trace["clear"] for trace in report["demolding"].values())
    else:
        assert not out.exists() and "fabkernel: " in capsys.readouterr().err


def test_linked_tori_are_refused_with_exit_2(tmp_path, capsys):
    torus = manifold3d.Manifold.revolve(manifold3d.CrossSection.circle(3.0, 16).translate((10.0, 0.0)), 32)
    vertices, faces = to_arrays(torus + torus.rotate((90, 0, 0)).translate((10.0, 0.0, 0.0)))
    source = tmp_path / "hopf.stl"
    trimesh.Trimesh(vertices, faces).export(source)
    assert main(["castable", str(source), "-o", str(tmp_path / "out.obj")]) == 2
    assert "linked parts" in capsys.readouterr().err
    assert sorted(path.name for path in tmp_path.iterdir()) == ["hopf.stl"]


def test_castable_command_takes_suggested_pins_and_weighted_faces(tmp_path):
    vertices, faces = _tilted_bar()
    source = tmp_path / "bar.stl"
    trimesh.Trimesh(vertices, faces).export(source)
    marks = tmp_path / "marks.txt"
    marks.write_text("0\n0\n3\n")  # face 0 twice, face 3 once
    out = tmp_path / "pinned.obj"
    status = main(["castable", str(source), "-o", str(out), "--plane", "0,0,1,0", "--suggest-pins", "1", "--weight-faces", str(marks), "--max-runs", "20"])
    report = json.loads((tmp_path / "pinned_castable.json").read_text())
    assert status in (0, 1) and len(report["pins"]) == 1  # one suggested medial point, snapped to a tetrahedral vertex


@pytest.mark.parametrize("content, message", [("zero\n", "must be a file of face indices"), ("99\n", "indices must be in 0..11")])
def test_bad_weight_face_files_exit_2_and_write_nothing(tmp_path, capsys, content, message):
    vertices, faces = _tilted_bar()
    source = tmp_path / "bar.stl"
    trimesh.Trimesh(vertices, faces).export(source)
    marks = tmp_path / "marks.txt"
    marks.write_text(content)
    assert main(["castable", str(source), "-o", str(tmp_path / "out.obj"), "--weight-faces", str(marks)]) == 2
    assert message in capsys.readouterr().err
    assert sorted(path.name for path in tmp_path.iterdir()) == ["bar.stl", "marks.txt"]
