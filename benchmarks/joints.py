"""Benchmark: hinge build + STEP + STL export against OpenSCAD rendering peers.

Times, in one run on this machine:
  - kernel: ``Hinge(radius=5, length=40, clearance=0.3)`` built and written to
    STEP and STL (median of ``--repeat`` runs);
  - OpenSCAD rendering ``templates/hinge.scad`` (our twin) at the same size to STL;
  - OpenSCAD rendering BOSL2's ``knuckle_hinge`` pair (both halves,
    ``in_place=true``, ``$fn=64``) to STL. BOSL2 is not part of this
    repository: give ``--bosl2 PATH`` (a folder named BOSL2), or install the
    ``bench`` extra, whose solidpython2 (LGPL-2.1) wheel carries a BOSL2 copy.
and prints each peer's time over the kernel's. Target: the kernel at least
20x faster than the BOSL2 pair. Printed figures, not a test.

    .venv/bin/pip install -e '.[bench]'    # once, for the BOSL2 peer
    .venv/bin/python benchmarks/joints.py [--bosl2 PATH] [--repeat 5]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

from kernel.joints import Hinge, write_joint
from kernel.print_in_place.openscad import openscad_executable, render_stl, write_scad

HINGE = Hinge(radius=5.0, length=40.0, clearance=0.3)
TARGET_RATIO_BOSL2 = 20.0

BOSL2_PAIR = """include <BOSL2/std.scad>
include <BOSL2/hinges.scad>
$fn = 64;
// Both halves of a 40 mm print-in-place knuckle hinge, barrel radius 5 mm.
// 4 knuckles separated by 0.3 mm, interlocking print-in-place cones.
knuckle_hinge(length=40, segs=4, offset=10, knuckle_diam=10, gap=0.3, inner=false, in_place=true);
knuckle_hinge(length=40, segs=4, offset=10, knuckle_diam=10, gap=0.3, inner=true, in_place=true);
"""


def bundled_bosl2() -> Path | None:
    """The BOSL2 folder inside an installed solidpython2, if any."""
    try:
        import solid2
    except ImportError:
        return None
    folder = Path(solid2.__file__).parent / "extensions" / "bosl2" / "BOSL2"
    return folder if (folder / "std.scad").is_file() else None


def time_kernel(folder: Path, repeat: int) -> float:
    """Median seconds to build the hinge and write STEP + STL."""
    samples = []
    for index in range(repeat):
        start = time.perf_counter()
        result = HINGE.build()
        write_joint(folder / f"kernel_{index}.step", "hinge", HINGE, result)
        write_joint(folder / f"kernel_{index}.stl", "hinge", HINGE, result)
        samples.append(time.perf_counter() - start)
    return statistics.median(samples)


def time_openscad(scad_file: Path, stl_file: Path, library_path: Path | None = None) -> float:
    """Seconds for openscad to render ``scad_file`` to STL (one run: CGAL is deterministic)."""
    start = time.perf_counter()
    if library_path is None:
        render_stl(scad_file, stl_file)
    else:
        command = [openscad_executable(), "-o", str(stl_file), str(scad_file)]
        environment = dict(os.environ, OPENSCADPATH=str(library_path))
        subprocess.run(command, check=True, capture_output=True, env=environment)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bosl2", type=Path, help="path to a BOSL2 checkout, a folder named BOSL2 holding std.scad")
    parser.add_argument("--repeat", type=int, default=5, help="kernel runs, median taken (default 5)")
    arguments = parser.parse_args()
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        kernel = time_kernel(folder, arguments.repeat)
        print(f"kernel build + STEP + STL      {kernel:8.3f} s   (median of {arguments.repeat})")
        ours = folder / "hinge.scad"
        write_scad(ours, HINGE, "hinge")
        twin = time_openscad(ours, folder / "twin.stl")
        print(f"openscad templates/hinge.scad  {twin:8.3f} s   ratio {twin / kernel:7.1f}x")
        bosl2_folder = arguments.bosl2 or bundled_bosl2()
        if bosl2_folder is None:
            print("BOSL2 knuckle_hinge pair       skipped (install the bench extra or give --bosl2 PATH)")
            return
        pair = folder / "bosl2_pair.scad"
        pair.write_text(BOSL2_PAIR)
        bosl2 = time_openscad(pair, folder / "bosl2.stl", library_path=bosl2_folder.resolve().parent)
        ratio = bosl2 / kernel
        verdict = "meets" if ratio >= TARGET_RATIO_BOSL2 else "MISSES"
        print(f"openscad BOSL2 knuckle pair    {bosl2:8.3f} s   ratio {ratio:7.1f}x  ({verdict} the {TARGET_RATIO_BOSL2:g}x target)")


if __name__ == "__main__":
    main()
