"""Benchmark: how fast the ``fabkernel`` command line starts, against ``python -c "import numpy"``.

Times, end to end in fresh processes (median of ``--repeat`` runs), in one run
on this machine:
  - ``python -c "import numpy"``, the peer every figure is divided by;
  - ``fabkernel --help`` and ``fabkernel joint hinge --help``: the parser only,
    which imports no geometry library (tests/cli/test_cli_start.py);
  - ``fabkernel joint hinge -o h.step -o h.stl`` in a temporary folder, the
    files checked (STEP read back to two valid solids, STL watertight), beside
    the in-process time of the same hinge's ``build()``: the rest is imports.
Each line gives the ratio to the numpy import and the process's peak RSS
(``os.wait4``). The target is ``--help`` within 3x of the numpy import.
Printed figures, not a test.

    .venv/bin/python benchmarks/cli_start.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

FABKERNEL = Path(sys.executable).with_name("fabkernel")
TARGET_HELP_RATIO = 3.0
"""``fabkernel --help`` may take at most this many times the numpy import."""


def run_once(command: list[str], folder: Path) -> tuple[float, float]:
    """(wall seconds, peak RSS in MB) of one run of ``command`` in ``folder``; raises if it fails."""
    start = time.perf_counter()
    process = subprocess.Popen(command, cwd=folder, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(process.pid, 0)
    seconds = time.perf_counter() - start
    process.returncode = os.waitstatus_to_exitcode(status)
    if process.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} exited with {process.returncode}: {process.stderr.read().decode()[-500:]}")
    process.stderr.close()
    return seconds, usage.ru_maxrss / 1024  # ru_maxrss is in kB on Linux


def median_run(command: list[str], repeat: int, fresh_folder: bool = False) -> tuple[float, float]:
    """(median wall seconds, largest peak RSS in MB) over ``repeat`` runs, each in a new temporary folder if asked."""
    samples = []
    with tempfile.TemporaryDirectory() as scratch:
        for index in range(repeat):
            folder = Path(scratch) / str(index) if fresh_folder else Path(scratch)
            folder.mkdir(exist_ok=True)
            samples.append(run_once(command, folder))
    return statistics.median(seconds for seconds, _ in samples), max(megabytes for _, megabytes in samples)


def checked_hinge_files(folder: Path) -> str:
    """What the written hinge files hold, or raise: the STEP read back, the STL watertight."""
    import trimesh

    from kernel.brep.export import read_step_bodies

    bodies = read_step_bodies(folder / "h.step")
    if len(bodies) != 2 or not all(body.is_valid for body in bodies.values()):
        raise RuntimeError(f"h.step: expected two valid solids, read {len(bodies)}")
    mesh = trimesh.load_mesh(folder / "h.stl")
    if not mesh.is_watertight:
        raise RuntimeError("h.stl: not watertight")
    return f"h.step: 2 valid solids; h.stl: {len(mesh.faces)} faces, watertight"


def in_process_hinge_build(repeat: int) -> float:
    """Median seconds of ``Hinge().build()`` in this process (imports done beforehand)."""
    from kernel.joints import Hinge

    Hinge().build()  # warm: the imports and OCCT's first use
    samples = []
    for _ in range(repeat):
        start = time.perf_counter()
        Hinge().build()
        samples.append(time.perf_counter() - start)
    return statistics.median(samples)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="runs of each command, median taken (default 5)")
    arguments = parser.parse_args()
    if not FABKERNEL.exists():
        raise SystemExit(f"no fabkernel console script beside {sys.executable}; pip install -e . first")
    repeat = arguments.repeat
    numpy_seconds, numpy_megabytes = median_run([sys.executable, "-c", "import numpy"], repeat)
    print(f"python -c 'import numpy'                    {numpy_seconds:7.3f} s   1.0x   {numpy_megabytes:6.0f} MB   (median of {repeat})")
    commands = {
        "fabkernel --help": ([str(FABKERNEL), "--help"], False),
        "fabkernel joint hinge --help": ([str(FABKERNEL), "joint", "hinge", "--help"], False),
        "fabkernel joint hinge -o h.step -o h.stl": ([str(FABKERNEL), "joint", "hinge", "-o", "h.step", "-o", "h.stl"], True),
    }
    figures = {}
    for name, (command, writes) in commands.items():
        seconds, megabytes = median_run(command, repeat, fresh_folder=writes)
        figures[name] = seconds
        print(f"{name:<43} {seconds:7.3f} s {seconds / numpy_seconds:5.1f}x   {megabytes:6.0f} MB")
    with tempfile.TemporaryDirectory() as scratch:
        run_once(commands["fabkernel joint hinge -o h.step -o h.stl"][0], Path(scratch))
        print(f"  files: {checked_hinge_files(Path(scratch))}")
    build = in_process_hinge_build(repeat)
    end_to_end = figures["fabkernel joint hinge -o h.step -o h.stl"]
    print(f"  in process: Hinge().build() {build:.3f} s of the {end_to_end:.3f} s end to end "
          f"(the rest: interpreter, imports, STEP and STL writing)")
    ratio = figures["fabkernel --help"] / numpy_seconds
    verdict = "within" if ratio <= TARGET_HELP_RATIO else "NOT within"
    print(f"fabkernel --help is {ratio:.2f}x the numpy import: {verdict} the {TARGET_HELP_RATIO:g}x target")


if __name__ == "__main__":
    main()
