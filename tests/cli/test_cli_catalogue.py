"""The bad-input catalogue of issue 19, run through the real ``fabkernel`` console script.

Each row is one hostile invocation: its inputs are small meshes and files
built here, its command line, the exit status it must end with and words
its message must contain. For every row: no traceback, no file in the
output area but the inputs (no partial or temporary file), every input
unchanged byte for byte, and no kernel stage started: piped stderr gets one
``fabkernel: <stage>`` line per stage, so a refusal before the work prints
none (a counter, not a clock). Each row starts one process (3-6 s of
imports), under a memory limit so a rule that is missing fails the row
instead of the machine; the selected rows run side by side
(:data:`ROW_WORKERS` at a time) before their checks.
"""

from __future__ import annotations

import hashlib
import os
import resource
import signal
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import trimesh

FABKERNEL = Path(sys.executable).with_name("fabkernel")
MEMORY_LIMIT_BYTES = 4 * 2**30
"""Address space a row may map: the imports map about 1.2 GB (numba, OCP, TBB); a missing limit would map
far more (``--wall 1e9`` was killed at 7 GB) and ends in MemoryError, exit 1, instead."""
ROW_TIMEOUT_SECONDS = 120
"""A row still running after this is a rule that is missing (a refusal takes seconds); the row fails."""
ROW_WORKERS = max(2, min(4, os.cpu_count() or 2))
"""Rows run at once: a row is mostly its process's imports, so on 2 cores two at a time halve the file's time."""
STAGE_PREFIX = "fabkernel: "
MESSAGE_KINDS = ("fabkernel: error:", "fabkernel: failed:", "fabkernel: interrupted")

pytestmark = pytest.mark.skipif(not FABKERNEL.exists(), reason="the fabkernel console script is not installed next to python")


def _box(path: Path) -> None:
    trimesh.creation.box((20.0, 20.0, 20.0)).export(path)


def _plate(path: Path) -> None:
    """An open 40 x 20 mm plate of 8 x 4 squares, the smallest shell ``ribs`` takes."""
    columns, rows = 8, 4
    x, y = np.meshgrid(np.linspace(0, 40, columns + 1), np.linspace(0, 20, rows + 1), indexing="ij")
    vertices = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    index = np.arange(x.size).reshape(columns + 1, rows + 1)
    corners = index[:-1, :-1].ravel(), index[1:, :-1].ravel(), index[1:, 1:].ravel(), index[:-1, 1:].ravel()
    faces = np.vstack([np.column_stack([corners[0], corners[1], corners[2]]), np.column_stack([corners[0], corners[2], corners[3]])])
    trimesh.Trimesh(vertices, faces, process=False).export(path)


def _tray(path: Path) -> None:
    """A 20 mm box without its top: an open tray."""
    box = trimesh.creation.box((20.0, 20.0, 20.0))
    keep = box.face_normals[:, 2] < 0.5
    trimesh.Trimesh(box.vertices, box.faces[keep], process=False).export(path)


def _overlapping_cubes(path: Path) -> None:
    """Two 20 mm cubes overlapping by 5 mm, as one mesh (no boolean): self-intersecting."""
    first = trimesh.creation.box((20.0, 20.0, 20.0))
    second = trimesh.creation.box((20.0, 20.0, 20.0))
    second.apply_translation((15.0, 5.0, 5.0))
    trimesh.util.concatenate([first, second]).export(path)


def _text(content: str):
    return lambda path: path.write_text(content)


def _folder(path: Path) -> None:
    path.mkdir()


def _folder_with(name: str):
    def make(path: Path) -> None:
        path.mkdir()
        (path / name).write_bytes(b"an earlier run")

    return make


def _locked_folder(path: Path) -> None:
    path.mkdir()
    path.chmod(0o500)


SETUP = {
    "box.stl": _box,
    "plate.stl": _plate,
    "tray.stl": _tray,
    "overlap.stl": _overlapping_cubes,
    "rdir": _folder,
    "dir.step": _folder,
    "dir.obj": _folder,
    "old.json": _text("{}"),
    "old.step": _text("an earlier run"),
    "old.obj": _text("an earlier run"),
    "moldout": _folder_with("box_half_1.stl"),
    "demoout": _folder_with("hinge.step"),
    "locked": _locked_folder,
    "bad_support.txt": _text("0 1 two\n"),
    "bad_load.txt": _text("0 0 -1\nnan 0 x\n"),
    "bad_faces.txt": _text("0\n1\nthree\n"),
}
"""What a row may find in its folder before it runs, by name."""

RIBS = ["--support", "boundary", "--load", "pressure:0.01", "--max-thickness", "4", "--cell-size", "10"]
"""A ``ribs`` command line that is complete but for the mesh and the outputs."""

ROOT_SEES_WRITABLE = "runs as root, for whom every folder is writable (os.access)"

CATALOGUE = [
    # id, files present, arguments, exit, words of the message
    ("analyze -o its input", ["box.stl"], ["analyze", "box.stl", "-o", "box.stl"], 2, ["box.stl", "is one of the inputs"]),
    ("castable -o its input", ["box.stl"], ["castable", "box.stl", "-o", "box.stl"], 2, ["is one of the inputs"]),
    ("ribs -o its input", ["plate.stl"], ["ribs", "plate.stl", *RIBS, "-o", "plate.stl"], 2, ["is one of the inputs"]),
    ("analyze -o ./its input", ["box.stl", "rdir"], ["analyze", "box.stl", "-o", "./rdir/../box.stl"], 2, ["is one of the inputs"]),
    ("analyze -o a folder", ["box.stl", "rdir"], ["analyze", "box.stl", "-o", "rdir"], 2, ["rdir", "is a folder"]),
    ("joint -o a folder", ["dir.step"], ["joint", "hinge", "-o", "dir.step"], 2, ["dir.step", "is a folder"]),
    ("castable -o a folder", ["box.stl", "dir.obj"], ["castable", "box.stl", "-o", "dir.obj"], 2, ["is a folder"]),
    ("ribs -o a folder", ["plate.stl", "dir.step"], ["ribs", "plate.stl", *RIBS, "-o", "dir.step"], 2, ["is a folder"]),
    ("mold -o a file", ["box.stl", "old.json"], ["mold", "box.stl", "-o", "old.json"], 2, ["old.json", "is a file"]),
    ("analyze -o existing", ["box.stl", "old.json"], ["analyze", "box.stl", "-o", "old.json"], 2, ["old.json", "exists", "--force"]),
    ("joint -o existing", ["old.step"], ["joint", "hinge", "-o", "old.step"], 2, ["exists", "--force"]),
    ("castable -o existing", ["box.stl", "old.obj"], ["castable", "box.stl", "-o", "old.obj"], 2, ["exists", "--force"]),
    ("ribs -o existing", ["plate.stl", "old.step"], ["ribs", "plate.stl", *RIBS, "-o", "old.step"], 2, ["exists", "--force"]),
    ("mold into earlier files", ["box.stl", "moldout"], ["mold", "box.stl", "-o", "moldout"], 2, ["box_half_1.stl", "exists", "--force"]),
    ("demo into earlier files", ["demoout"], ["demo", "-o", "demoout"], 2, ["hinge.step", "exists", "--force"]),
    ("analyze -o a locked folder", ["box.stl", "locked"], ["analyze", "box.stl", "-o", "locked/r.json"], 2, ["can't be written"]),
    ("analyze -o /proc", ["box.stl"], ["analyze", "box.stl", "-o", "/proc/1/r.json"], 2, ["can't be written"]),
    ("mold -o /proc", ["box.stl"], ["mold", "box.stl", "-o", "/proc/1/box_mold"], 2, ["can't be written"]),
    ("analyze -o a missing folder", ["box.stl"], ["analyze", "box.stl", "-o", "missing/r.json"], 2, ["missing", "does not exist"]),
    ("joint -o a missing folder", [], ["joint", "slider", "-o", "missing/s.step"], 2, ["does not exist"]),
    ("mold -o in a missing folder", ["box.stl"], ["mold", "box.stl", "-o", "missing/box_mold"], 2, ["does not exist"]),
    ("analyze -o r.txt", ["box.stl"], ["analyze", "box.stl", "-o", "r.txt"], 2, ["r.txt", ".json"]),
    ("joint --split with .step", [], ["joint", "hinge", "--split", "-o", "h.step"], 2, ["split", ".stl"]),
    ("joint -o twice", [], ["joint", "hinge", "-o", "h.stl", "-o", "./h.stl"], 2, ["named twice"]),
    ("analyze a missing mesh", [], ["analyze", "nofile.stl"], 2, ["nofile.stl", "no such file"]),
    ("castable missing --weight-faces", ["box.stl"], ["castable", "box.stl", "--weight-faces", "nofile.txt"], 2, ["nofile.txt", "no such file"]),
    ("mold missing --weight-faces", ["box.stl"], ["mold", "box.stl", "--deform", "--weight-faces", "nofile.txt"], 2, ["nofile.txt", "no such file"]),
    ("ribs missing support file", ["plate.stl"], ["ribs", "plate.stl", *RIBS, "--support", "file:nofile.txt"], 2, ["nofile.txt", "no such file"]),
    ("ribs missing load file", ["plate.stl"], ["ribs", "plate.stl", *RIBS, "--load", "file:nofile.txt"], 2, ["nofile.txt", "no such file"]),
    ("ribs bad support file", ["plate.stl", "bad_support.txt"], ["ribs", "plate.stl", *RIBS, "--support", "file:bad_support.txt"], 2,
     ["support file", "'two' is not a whole number", "vertex indices"]),
    ("ribs bad load file", ["plate.stl", "bad_load.txt"], ["ribs", "plate.stl", *RIBS, "--load", "file:bad_load.txt"], 2,
     ["load file", "'x' is not a number", "fx fy fz"]),
    ("castable bad --weight-faces", ["box.stl", "bad_faces.txt"], ["castable", "box.stl", "--weight-faces", "bad_faces.txt"], 2,
     ["weight faces", "'three' is not a whole number"]),
    ("joint --radius -inf", [], ["joint", "hinge", "--radius", "-inf", "-o", "h.step"], 2, ["radius = -inf", "finite"]),
    ("joint --min-angle -1e2", [], ["joint", "hinge", "--min-angle", "-1e2", "--max-angle", "-2e2", "-o", "h.step"], 2,
     ["max_angle = -200.0", "min_angle"]),
    ("joint --min-angle -1e3", [], ["joint", "hinge", "--min-angle", "-1e3", "-o", "h.step"], 2, ["min_angle = -1000.0"]),
    ("ribs --max-thickness -inf", ["plate.stl"], ["ribs", "plate.stl", *RIBS, "--max-thickness", "-inf"], 2, ["max_thickness"]),
    ("castable --suggest-pins -1", ["box.stl"], ["castable", "box.stl", "--suggest-pins", "-1"], 2, ["suggest_pins"]),
    ("castable --suggest-pins 100000", ["box.stl"], ["castable", "box.stl", "--suggest-pins", "100000"], 2, ["suggest_pins"]),
    ("castable --max-runs 1000000", ["box.stl"], ["castable", "box.stl", "--max-runs", "1000000"], 2, ["max_runs", "MAXIMUM_DEFORM_RUNS"]),
    ("ribs negative gravity density", ["plate.stl"], ["ribs", "plate.stl", *RIBS, "--load", "gravity:-1240,2"], 2, ["density"]),
    ("ribs --cell-size 1e-3", ["plate.stl"], ["ribs", "plate.stl", *RIBS, "--cell-size", "1e-3"], 2, ["cell_size"]),
    ("mold --cavities 100x100", ["box.stl"], ["mold", "box.stl", "--cavities", "100x100"], 2, ["columns"]),
    ("mold --channel-sides 1000000", ["box.stl"], ["mold", "box.stl", "--channel-sides", "1000000"], 2, ["channel_sides"]),
    ("mold --wall 1e9", ["box.stl"], ["mold", "box.stl", "--wall", "1e9"], 2, ["wall"]),
    ("mold --scale 1e9", ["box.stl"], ["mold", "box.stl", "--scale", "1e9"], 2, ["scale"]),
    ("analyze --units and --scale", ["box.stl"], ["analyze", "box.stl", "--units", "cm", "--scale", "2"], 2, ["scale = 2", "not both"]),
    ("mold --units parsec", ["box.stl"], ["mold", "box.stl", "--units", "parsec"], 2, ["--units", "parsec"]),
    ("mold --state missing", ["box.stl"], ["mold", "box.stl", "--state", "nofile.json"], 2, ["nofile.json", "no such file"]),
    ("mold --state not a castable report", ["box.stl", "old.json"], ["mold", "box.stl", "--state", "old.json"], 2,
     ["old.json", "not a report of `fabkernel castable`"]),
    ("joint hinge --length 100000", [], ["joint", "hinge", "--length", "100000", "-o", "h.step"], 2, ["length"]),
    ("mold a self-intersecting mesh", ["overlap.stl"], ["mold", "overlap.stl"], 2, ["self-intersect"]),
    ("ribs on a closed box", ["box.stl"], ["ribs", "box.stl", *RIBS], 2, ["shell"]),
    ("ribs on an open tray", ["tray.stl"], ["ribs", "tray.stl", *RIBS], 2, ["shell"]),
]
"""The catalogue: every bad command-line input issue 19 names, and the checks that guard them."""


def _limited() -> None:
    """In the child: a memory ceiling, and a process group of its own to end it by."""
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT_BYTES, MEMORY_LIMIT_BYTES))
    os.setpgrp()


@dataclass(frozen=True)
class RowRun:
    """One catalogue row, run: the folder's entries before and after, and the process (None if it timed out)."""

    before: dict[str, str]
    after: dict[str, str]
    ran: subprocess.CompletedProcess | None
    stderr: str


def run_fabkernel(arguments: list[str], folder: Path, timeout: float = ROW_TIMEOUT_SECONDS) -> subprocess.CompletedProcess | None:
    """``fabkernel *arguments`` in ``folder`` with piped output; None when it ran past ``timeout`` (its group is killed)."""
    process = subprocess.Popen([str(FABKERNEL), *arguments], cwd=folder, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, preexec_fn=_limited)
    try:
        out, err = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        process.communicate()
        return None
    return subprocess.CompletedProcess(process.args, process.returncode, out, err)


def _runs_row(files: list[str]) -> bool:
    return not ("locked" in files and os.geteuid() == 0)


@pytest.fixture(scope="module")
def catalogue_runs(request, tmp_path_factory) -> dict[str, RowRun]:
    """The rows this session selected, each in a folder of its own with its inputs, run :data:`ROW_WORKERS` at a time."""
    selected = {item.callspec.id for item in request.session.items
                if getattr(item, "originalname", "") == "test_bad_input_is_refused_before_any_work"}
    rows = [row for row in CATALOGUE if row[0] in selected and _runs_row(row[1])]
    folders = {}
    for name, files, *_ in rows:
        folders[name] = tmp_path_factory.mktemp("row")
        for file in files:
            SETUP[file](folders[name] / file)

    def run(row) -> RowRun:
        name, _, arguments, _, _ = row
        before = snapshot(folders[name])
        try:
            ran = run_fabkernel(arguments, folders[name])
        finally:
            if (folders[name] / "locked").exists():
                (folders[name] / "locked").chmod(0o700)
        return RowRun(before, snapshot(folders[name]), ran, "" if ran is None else ran.stderr)

    with ThreadPoolExecutor(ROW_WORKERS) as pool:
        return dict(zip((row[0] for row in rows), pool.map(run, rows)))


def stage_lines(stderr: str) -> list[str]:
    """The lines of piped stderr that say a kernel stage started (not the error message)."""
    return [line for line in stderr.splitlines() if line.startswith(STAGE_PREFIX) and not line.startswith(MESSAGE_KINDS)]


def snapshot(folder: Path) -> dict[str, str]:
    """Every entry under ``folder`` (relative path) with the SHA-256 of its bytes ("folder" for a folder)."""
    entries = {}
    for path in sorted(folder.rglob("*")):
        key = str(path.relative_to(folder))
        entries[key] = "folder" if path.is_dir() else hashlib.sha256(path.read_bytes()).hexdigest()
    return entries


@pytest.mark.parametrize("name, files, arguments, status, words", CATALOGUE, ids=[row[0] for row in CATALOGUE])
def test_bad_input_is_refused_before_any_work(catalogue_runs, name, files, arguments, status, words):
    if not _runs_row(files):
        pytest.skip(ROOT_SEES_WRITABLE + "; the /proc rows check an unwritable folder instead")
    row = catalogue_runs[name]
    assert row.ran is not None, f"fabkernel {' '.join(arguments)} still ran after {ROW_TIMEOUT_SECONDS} s (a missing limit?)"
    assert "Traceback" not in row.ran.stderr + row.ran.stdout
    assert row.ran.returncode == status, row.stderr[-2000:]
    message = row.stderr.lower()
    missing = [word for word in words if word.lower() not in message]
    assert not missing, f"{missing} not in: {row.stderr[-2000:]}"
    assert stage_lines(row.stderr) == [], "a kernel stage started before the refusal"
    assert row.after == row.before  # nothing written, no temporary left, every input unchanged


def test_the_catalogue_covers_every_command_that_writes():
    commands = {row[2][0] for row in CATALOGUE}
    assert commands == {"joint", "analyze", "castable", "mold", "ribs", "demo"}


def test_links_to_an_input_are_the_input_and_force_never_overwrites_one(tmp_path):
    from kernel.cli.paths import check_outputs

    source = tmp_path / "part.stl"
    _box(source)
    (tmp_path / "hard.stl").hardlink_to(source)
    (tmp_path / "soft.stl").symlink_to(source)
    for name in ("hard.stl", "soft.stl", "part.stl"):
        with pytest.raises(ValueError, match="is one of the inputs"):
            check_outputs([tmp_path / name], [source], force=True)
    (tmp_path / "old.json").write_text("{}")
    with pytest.raises(ValueError, match="old.json'. exists; pass --force"):
        check_outputs([tmp_path / "old.json"], [source])
    check_outputs([tmp_path / "old.json", tmp_path / "new.png"], [source], force=True)
