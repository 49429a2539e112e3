"""Benchmark: the complete two-piece mold of Spot against OpenSCAD's bare difference.

Times, in one run on this machine, for ``../shared/meshes/spot/spot.obj``
(23,062 faces) scaled to about 90 mm:

  - fabkernel: the complete mold (block aligned to the cut plane, cavity,
    drafted pour spout and vents, 2 wedge slits, 4 registration keys placed by exact
    distance queries, halves split and checked, minimum walls measured) with
    :func:`kernel.casting.mold.box.build_mold_unchecked` at Spot's optimal plane
    (median of ``--repeat`` runs). Spot is not castable as it is (energy > 0,
    so ``fabkernel mold`` refuses it); the geometry is the same work;
  - the demolding proof of that mold: the continuous one (the volume each
    half sweeps on its whole path, :mod:`kernel.casting.mold.sweep_proof`) and the flood
    of the closed mold's empty space (:mod:`kernel.casting.mold.cavity_access`), beside
    the build (target: within 10x of it), and the stepped one it replaced (0.5
    mm steps, 632 poses, 80x the build) as the old peer;
  - manifold3d's bare ``block - cast`` (the same block);
  - OpenSCAD 2021 rendering ``difference(){ cube(...); import("spot.stl"); }``
    with the same block, to STL;
  - the whole chain a user runs, :func:`kernel.casting.mold.pipeline.make_mold`
    (plane search, build, demolding proof), on the castable sample figurine
    (7,896 faces), with the share of each stage.

and prints OpenSCAD's time over the complete mold's. Target: at least 50x.
The proofs' interference is not zero: Spot is not castable at this plane.
Printed figures, not a test.

    .venv/bin/python benchmarks/mold_box.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import trimesh

from kernel.casting.analysis.search import best_state
from kernel.casting.mold.box import build_mold_unchecked
from kernel.casting.mold.demolding import mold_demolding, stepped_demolding
from kernel.casting.mold.pipeline import make_mold
from kernel.casting.mold.settings import MoldBox
from kernel.mesh.io import read_mesh
from kernel.mesh.manifold import to_manifold
from kernel.print_in_place.openscad import openscad_executable
from kernel.samples.figurine import figurine

SPOT = Path(__file__).resolve().parents[2] / "shared" / "meshes" / "spot" / "spot.obj"
SCALE = 50.0
"""Spot's file is about 1.8 units tall; 50 mm per unit makes a 90 mm cow."""
TARGET_RATIO = 50.0
PROOF_TARGET_RATIO = 10.0
"""The continuous demolding proof's time over the build's, at most (issue 20)."""


def _timed(function, repeat: int):
    times, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - start)
    return statistics.median(times), result


def _openscad_difference(cast_stl: Path, low: np.ndarray, size: np.ndarray, out_dir: Path) -> float:
    scad = out_dir / "spot_difference.scad"
    scad.write_text(
        f'difference() {{ translate([{", ".join(map(str, low))}]) cube([{", ".join(map(str, size))}]); '
        f'import("{cast_stl}"); }}\n'
    )
    start = time.perf_counter()
    subprocess.run([openscad_executable(), "-o", str(out_dir / "spot_difference.stl"), str(scad)], check=True, capture_output=True)
    return time.perf_counter() - start


def _staged_make_mold() -> tuple[float, dict[str, float]]:
    """Seconds of one :func:`make_mold` of the figurine, and of each stage by its first message."""
    vertices, faces = figurine()
    marks: list[tuple[float, str]] = []
    start = time.perf_counter()
    make_mold(vertices, faces, MoldBox(), progress=lambda done, total, message: marks.append((time.perf_counter(), message)))
    end = time.perf_counter()
    starts = {"search": start}
    for moment, message in marks:
        if message == "demolding proof" and "proof" not in starts:
            starts["proof"] = moment
        elif message == "layout" and "build" not in starts:
            starts["build"] = moment
    bounds = [*sorted(starts.items(), key=lambda item: item[1]), ("end", end)]
    return end - start, {name: bounds[index + 1][1] - moment for index, (name, moment) in enumerate(bounds[:-1])}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs of the kernel's mold (median)")
    arguments = parser.parse_args()
    mesh = read_mesh(SPOT)
    vertices = mesh.vertices * SCALE
    state = best_state(vertices, mesh.faces).state
    box = MoldBox(keys=4, slits=2)
    mold_time, mold = _timed(lambda: build_mold_unchecked(state, box), arguments.repeat)
    proof_time, proofs = _timed(lambda: mold_demolding(mold), arguments.repeat)
    flood_time, access = _timed(lambda: dataclasses.replace(mold).access, arguments.repeat)  # a fresh copy: access is cached
    stepped_start = time.perf_counter()
    traces = stepped_demolding(mold)
    stepped_time = time.perf_counter() - stepped_start
    block = mold.block
    cast = to_manifold(vertices, mesh.faces, "spot")
    bare_time, _ = _timed(lambda: (block - cast).volume(), arguments.repeat)
    corners = mold.frame.to_world(np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)]) * mold.block_size + mold.block_low)
    with tempfile.TemporaryDirectory() as folder:
        cast_stl = Path(folder) / "spot.stl"
        trimesh.Trimesh(vertices, mesh.faces).export(cast_stl)
        # OpenSCAD's cube is axis-aligned: give it the world box around the plane-aligned block.
        low, high = corners.min(axis=0), corners.max(axis=0)
        openscad_time = _openscad_difference(cast_stl, low, high - low, Path(folder))
    print(f"spot.obj: {len(mesh.faces)} faces, scaled x{SCALE:g}; block {' x '.join(f'{v:.1f}' for v in mold.block_size)} mm")
    vents = sum(channel.kind == "vent" for channel in mold.channels)
    print(f"  fabkernel complete mold (spout, {vents} vents, 2 slits, 4 keys): {mold_time:.3f} s "
          f"(halves {mold.half_1.num_tri()} + {mold.half_2.num_tri()} triangles)")
    proof_ratio = (proof_time + flood_time) / mold_time
    print(f"  demolding proof, continuous (4 paths swept whole): {proof_time:.3f} s; "
          f"largest swept interference {max(proof.largest_interference for proof in proofs.values()):.3g} mm^3 "
          f"(locked: {', '.join(name for name, proof in proofs.items() if not proof.clear) or 'none'})")
    print(f"  cavity flood (every body reached from outside: {access.reachable}): {flood_time:.3f} s")
    print(f"  proof = sweeps + flood: {proof_time + flood_time:.3f} s = {proof_ratio:.1f}x the mold "
          f"(target <= {PROOF_TARGET_RATIO:g}x: {'met' if proof_ratio <= PROOF_TARGET_RATIO else 'NOT met'})")
    print(f"  demolding proof, stepped (old peer, 0.5 mm steps): {stepped_time:.3f} s = {stepped_time / mold_time:.1f}x the mold, "
          f"{sum(len(trace.distances) for trace in traces.values())} poses, "
          f"largest sampled interference {max(trace.largest_interference for trace in traces.values()):.3g} mm^3 "
          f"(locked: {', '.join(name for name, trace in traces.items() if not trace.clear) or 'none'})")
    print(f"  manifold3d bare block - cast: {bare_time:.3f} s")
    print(f"  OpenSCAD 2021 bare difference: {openscad_time:.2f} s")
    ratio = openscad_time / mold_time
    print(f"  OpenSCAD bare difference / fabkernel complete mold: {ratio:.1f}x (target >= {TARGET_RATIO:g}x: "
          f"{'met' if ratio >= TARGET_RATIO else 'NOT met'})")
    total, stages = _staged_make_mold()
    print(f"figurine: make_mold (search, build, proof) {total:.2f} s: "
          + ", ".join(f"{name} {seconds:.2f} s" for name, seconds in stages.items()))


if __name__ == "__main__":
    main()
