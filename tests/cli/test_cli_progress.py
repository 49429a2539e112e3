"""What ``fabkernel`` prints where: lines when piped, a bar on a terminal, ``--quiet``, ``--json``, Ctrl-C.

Runs the real console script as a subprocess (piped, or with stderr on a
pseudo-terminal) and :class:`kernel.cli.progress.Reporter` on string streams.
"""

from __future__ import annotations

import io
import json
import os
import pty
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import trimesh

from kernel.cli.progress import STAGE_PREFIX, Reporter, stage_of

FABKERNEL = Path(sys.executable).with_name("fabkernel")
needs_script = pytest.mark.skipif(not FABKERNEL.exists(), reason="the fabkernel console script is not installed next to python")


def _stages(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if line.startswith(STAGE_PREFIX)]


@pytest.fixture(scope="module")
def figurine_file(tmp_path_factory):
    from kernel.samples.figurine import figurine

    path = tmp_path_factory.mktemp("cast") / "bear.stl"
    trimesh.Trimesh(*figurine(scale=0.7, segments=32)).export(path)
    return path


@needs_script
def test_piped_mold_prints_one_line_per_stage_and_json_equals_the_report(figurine_file, tmp_path):
    out = tmp_path / "bear_mold"
    ran = subprocess.run([str(FABKERNEL), "mold", str(figurine_file), "-o", str(out), "--json"],
                         capture_output=True, text=True, stdin=subprocess.DEVNULL)
    assert ran.returncode == 0, ran.stderr
    assert "\r" not in ran.stderr and "\r" not in ran.stdout
    stages = _stages(ran.stderr)
    assert stages == ran.stderr.splitlines()  # nothing on stderr but stage lines
    assert len(stages) >= 4  # cut plane, mold layout ..., demolding proof, writing
    keys = [stage_of(line) for line in stages]
    assert all(first != second for first, second in zip(keys, keys[1:]))  # a line when the stage changes, not per step
    assert json.loads(ran.stdout) == json.loads((out / "bear_mold.json").read_text())


@needs_script
def test_quiet_prints_nothing_and_json_says_what_was_written(tmp_path):
    quiet = subprocess.run([str(FABKERNEL), "joint", "slider", "--quiet", "-o", "s.step"], cwd=tmp_path,
                           capture_output=True, text=True, stdin=subprocess.DEVNULL)
    assert quiet.returncode == 0 and quiet.stdout == "" and quiet.stderr == ""
    assert (tmp_path / "s.step").stat().st_size > 0
    ran = subprocess.run([str(FABKERNEL), "joint", "hinge", "--json", "-o", "h.stl", "--split", "-o", "h.scad"], cwd=tmp_path,
                         capture_output=True, text=True, stdin=subprocess.DEVNULL)
    assert ran.returncode == 0, ran.stderr
    report = json.loads(ran.stdout)
    assert report["files"] == ["h_A.stl", "h_B.stl", "h.scad"]
    assert report["joint"] == "hinge" and report["motion"]["kind"] == "revolute"
    for name in ("A", "B"):
        mesh = trimesh.load_mesh(tmp_path / f"h_{name}.stl")
        assert mesh.volume == pytest.approx(report["volumes_mm3"][name], rel=5e-3)


@needs_script
def test_a_terminal_gets_a_bar(tmp_path):
    controller, terminal = pty.openpty()
    try:
        ran = subprocess.run([str(FABKERNEL), "joint", "slider", "-o", "s.step"], cwd=tmp_path, stdout=subprocess.PIPE,
                             stderr=terminal, stdin=subprocess.DEVNULL, text=True)
        os.close(terminal)
        terminal = -1
        shown = b""
        while True:
            try:
                chunk = os.read(controller, 4096)
            except OSError:  # Linux: EIO once the terminal's other end is closed
                break
            if not chunk:
                break
            shown += chunk
    finally:
        os.close(controller)
        if terminal >= 0:
            os.close(terminal)
    assert ran.returncode == 0
    assert b"\r[" in shown and b"] 2/2 done" in shown


def test_reporter_draws_frames_only_on_a_terminal():
    bar, lines = io.StringIO(), io.StringIO()
    for stream, terminal in ((bar, True), (lines, False)):
        reporter = Reporter(err=stream, out=io.StringIO(), terminal=terminal)
        for done in range(4):
            reporter.progress(done, 3, f"sampling planes {done}")
        reporter.progress(0, 1, "writing")
    assert bar.getvalue().count("\r") == 5
    assert "\r" not in lines.getvalue()
    assert lines.getvalue().splitlines() == ["fabkernel: sampling planes 0", "fabkernel: writing"]


def test_reporter_quiet_and_json_keep_stdout_for_the_report():
    out, err = io.StringIO(), io.StringIO()
    reporter = Reporter(json_output=True, out=out, err=err, terminal=False)
    reporter.say("block 10 x 10 x 10 mm")
    reporter.result({"energy": 0.0})
    assert json.loads(out.getvalue()) == {"energy": 0.0}
    quiet = Reporter(quiet=True, out=out, err=err, terminal=True)
    quiet.progress(0, 1, "layout")
    quiet.say("not shown")
    quiet.error("error", "shown")
    assert err.getvalue() == "fabkernel: error: shown\n"


@needs_script
def test_ctrl_c_on_a_running_mold_exits_130_and_leaves_nothing(tmp_path):
    sphere = trimesh.creation.icosphere(subdivisions=5, radius=30.0)  # 20,480 faces, 60 mm across
    source = tmp_path / "sphere.stl"
    sphere.export(source)
    out = tmp_path / "sphere_mold"
    process = subprocess.Popen([str(FABKERNEL), "mold", str(source), "-o", str(out)], cwd=tmp_path, stdin=subprocess.DEVNULL,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        first = process.stderr.readline()  # the first stage line: the work has started
        assert first.startswith(STAGE_PREFIX), first
        process.send_signal(signal.SIGINT)
        out_text, rest = process.communicate(timeout=300)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode == 130, first + rest
    assert "Traceback" not in first + rest + out_text
    assert rest.splitlines()[-1] == "fabkernel: interrupted"
    assert sorted(path.name for path in tmp_path.rglob("*")) == ["sphere.stl"]  # no partial, no temporary, no folder


@needs_script
@pytest.mark.parametrize("share", [0.1, 0.3, 0.5])  # of the import time measured just before: inside it
def test_ctrl_c_while_the_command_line_is_still_importing_exits_130_without_a_traceback(tmp_path, share):
    """kernel.cli.command holds SIGINT through the command line's imports and the handler's (``joint hinge``
    imports kernel.joints: build123d, OCP), where OCP turned it into "ImportError: initialization failed" and
    another import swallowed it (the hinge was written)."""
    probe = ("import time; start = time.perf_counter(); import kernel.cli.app, kernel.joints; "
             "print(time.perf_counter() - start)")
    import_seconds = float(subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout)
    if import_seconds < 0.5:
        pytest.skip(f"the hinge command imports in {import_seconds:.2f} s here, too fast to interrupt inside")
    process = subprocess.Popen([str(FABKERNEL), "joint", "hinge", "-o", "h.step"], cwd=tmp_path, stdin=subprocess.DEVNULL,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        time.sleep(share * import_seconds)
        process.send_signal(signal.SIGINT)
        stdout, stderr = process.communicate(timeout=60)
    finally:
        process.kill()
        process.wait()
    assert process.returncode == 130, stderr
    assert stderr.strip() == "fabkernel: interrupted"  # no traceback, no stage started
    assert stdout == "" and list(tmp_path.iterdir()) == []
