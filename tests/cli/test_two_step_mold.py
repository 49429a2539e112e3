"""From a shape that needs deforming to a mold that opens: `castable` then `mold`, or `mold --deform` (issue 20).

Through the real console script, as a user runs it. The shape is a 20 x 5 x 5 mm
bar turned 30 degrees against a cut plane that is itself tilted and shifted, so
the parting line runs at generic coordinates (on z = 0 any rounding of a zero
stays zero and hides the trouble). fTetWild's tetrahedra vary from run to run
(tests/casting/deformation/test_job.py), so each test asserts what holds in every run in
which the deformation succeeds, and that it did succeed.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import manifold3d
import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from kernel.casting.analysis.castability import CastState, castability_energy, castable_energy_limit
from kernel.cli.app import main
from kernel.mesh.io import read_mesh
from kernel.mesh.manifold import to_arrays

SCRIPT = Path(sys.executable).with_name("fabkernel")
TURN = Rotation.from_euler("xyz", (20.0, 0.0, 35.0), degrees=True).as_matrix()
SHIFT = np.array([5.0, -3.0, 7.0])
NORMAL = TURN @ np.array([0.0, 0.0, 1.0])
PLANE = ",".join(repr(float(value)) for value in (*NORMAL, NORMAL @ SHIFT))
MOLD_OPTIONS = ["--keys", "0", "--slits", "0", "--wall", "4"]  # the best directions run along the bar: keys would lock


def _bar() -> tuple[np.ndarray, np.ndarray]:
    vertices, faces = to_arrays(manifold3d.Manifold.cube((20.0, 5.0, 5.0), True).rotate((0.0, 30.0, 0.0)))
    return vertices @ TURN.T + SHIFT, faces


def _fabkernel(folder: Path, *arguments: str) -> subprocess.CompletedProcess:
    if not SCRIPT.exists():
        pytest.skip("console script not installed in this environment")
    return subprocess.run([str(SCRIPT), *arguments], capture_output=True, text=True, cwd=folder)


def _check_mold(folder: Path, ran: subprocess.CompletedProcess, cast: Path) -> dict:
    """The mold opened (exit 0, proof clear) and its cavity is the cast: same volume."""
    assert ran.returncode == 0, ran.stderr
    assert "demolding proof clear" in ran.stdout
    report = json.loads(next(folder.glob("*_mold.json")).read_text())
    assert all(trace["clear"] for trace in report["demolding"].values())
    assert report["volumes_mm3"]["cavities"] == pytest.approx(read_mesh(cast).volume, rel=1e-6)
    return report


@pytest.fixture(scope="module")
def castable_bar(tmp_path_factory):
    folder = tmp_path_factory.mktemp("two_step")
    trimesh.Trimesh(*_bar()).export(folder / "bar.stl")
    ran = _fabkernel(folder, "castable", "bar.stl", "--plane", PLANE, "--max-runs", "40", "--quiet")
    return folder, ran


def test_the_bar_needs_deforming():
    vertices, faces = _bar()
    state = CastState(vertices, faces, NORMAL, NORMAL @ SHIFT, NORMAL, -NORMAL)
    assert castability_energy(state) > 1e3 * castable_energy_limit(state)


def test_castable_writes_the_parting_line_on_the_plane(castable_bar):
    folder, ran = castable_bar
    assert ran.returncode == 0, ran.stderr
    report = json.loads((folder / "bar_castable_castable.json").read_text())
    cast = read_mesh(folder / "bar_castable.obj")
    normal, offset = np.array(report["plane"]["normal"]), report["plane"]["offset"]
    heights = np.abs(cast.vertices @ normal - offset)
    # The parting line's vertices: at trimesh's default 8 decimals they came back up to 5e-9 mm
    # off the plane, so 1e-8 selects them either way; a vertex the deformation merely left near
    # the plane (5.3e-7 mm on one run's tetrahedra) is not one of them.
    on_line = heights < 1e-8
    assert on_line.sum() >= 3 and heights[on_line].max() <= 1e-13
    state = CastState(cast.vertices, cast.faces, normal, offset, report["direction_1"], report["direction_2"], report["tolerance"])
    assert castability_energy(state) <= castable_energy_limit(state)  # what was written is what was judged


def test_castable_then_mold_with_the_castable_report(castable_bar):
    folder, _ = castable_bar
    out = folder / "with_state"
    ran = _fabkernel(folder, "mold", "bar_castable.obj", "--state", "bar_castable_castable.json", "-o", out.name, *MOLD_OPTIONS)
    report = _check_mold(out, ran, folder / "bar_castable.obj")
    castable = json.loads((folder / "bar_castable_castable.json").read_text())
    assert report["plane"]["normal"] == pytest.approx(castable["plane"]["normal"], abs=1e-12)
    assert report["direction_1"] == pytest.approx(castable["direction_1"], abs=1e-12)


def test_castable_then_mold_with_its_plane(castable_bar):
    """With --plane the directions are searched again at tau = 0; what rounding leaves is within the tolerance."""
    folder, _ = castable_bar
    castable = json.loads((folder / "bar_castable_castable.json").read_text())
    plane = ",".join(repr(value) for value in (*castable["plane"]["normal"], castable["plane"]["offset"]))
    out = folder / "with_plane"
    ran = _fabkernel(folder, "mold", "bar_castable.obj", "--plane", plane, "-o", out.name, *MOLD_OPTIONS)
    _check_mold(out, ran, folder / "bar_castable.obj")


def test_mold_deform_also_writes_the_cast(tmp_path):
    trimesh.Trimesh(*_bar()).export(tmp_path / "bar.stl")
    out = tmp_path / "bar_mold"
    ran = _fabkernel(tmp_path, "mold", "bar.stl", "--deform", "--plane", PLANE, "--max-runs", "40", "-o", out.name, *MOLD_OPTIONS)
    cast = out / "bar_castable.obj"
    report = _check_mold(out, ran, cast)
    assert report["deformation"]["castable"] and report["deformation"]["cast"] == str(Path(out.name) / cast.name)
    assert str(Path(out.name) / cast.name) in ran.stdout.splitlines()


def test_two_runs_of_castable_write_identical_files(tmp_path):
    """Issue 20: two identical runs gave different results. fTetWild's tetrahedra come from the cache
    (filled by the first run, read by the second: one entry, not rewritten), the rest is deterministic."""
    if not SCRIPT.exists():
        pytest.skip("console script not installed in this environment")
    trimesh.Trimesh(*_bar()).export(tmp_path / "bar.stl")
    cache = tmp_path / "tetrahedra"
    environment = dict(os.environ, FABKERNEL_CACHE_DIR=str(cache))
    written = []
    for name in ("first", "second"):
        ran = subprocess.run([str(SCRIPT), "castable", "bar.stl", "--plane", PLANE, "--max-runs", "40", "--quiet",
                              "-o", f"{name}.obj"], capture_output=True, text=True, cwd=tmp_path, env=environment)
        assert ran.returncode == 0, ran.stderr
        written.append([entry.stat().st_mtime_ns for entry in cache.glob("*.npz")])
    assert len(written[0]) == 1 and written[1] == written[0]
    assert (tmp_path / "first.obj").read_bytes() == (tmp_path / "second.obj").read_bytes()
    assert (tmp_path / "first_displacement.png").read_bytes() == (tmp_path / "second_displacement.png").read_bytes()
    reports = [json.loads((tmp_path / f"{name}_castable.json").read_text()) for name in ("first", "second")]
    assert [report.pop("output") for report in reports] == ["first.obj", "second.obj"]
    assert reports[0] == reports[1] and reports[0]["castable"]


@pytest.mark.parametrize("content, message", [
    ('{"plane": {"normal": [0, 0, 1], "offset": 0}, "direction_1": [0, 0, 1]}', "not a report of `fabkernel castable`"),
    ("not json", "can't be read as JSON"),
])
def test_a_state_that_is_not_a_castable_report_is_refused(tmp_path, capsys, content, message):
    trimesh.Trimesh(*_bar()).export(tmp_path / "bar.stl")
    (tmp_path / "state.json").write_text(content)
    out = tmp_path / "never"
    assert main(["mold", str(tmp_path / "bar.stl"), "--state", str(tmp_path / "state.json"), "-o", str(out)]) == 2
    error = capsys.readouterr().err
    assert message in error and "state " in error
    assert not out.exists()


def test_state_and_plane_together_are_refused(tmp_path, capsys):
    trimesh.Trimesh(*_bar()).export(tmp_path / "bar.stl")
    (tmp_path / "state.json").write_text("{}")
    assert main(["mold", str(tmp_path / "bar.stl"), "--state", str(tmp_path / "state.json"), "--plane", PLANE,
                 "-o", str(tmp_path / "never")]) == 2
    assert "can't go with --plane" in capsys.readouterr().err and not (tmp_path / "never").exists()
