"""Benchmark: castability energy, direction tests and optimal directions.

Printed figures, not a test; each against a peer measured in the same run
or the seed's published figure (marked as such).

1. Energy and gradient on a ~100k-face mesh (Spot subdivided once) against
   one pass that reads the vertex and face arrays (gathers the corners and
   sums them: the memory-bound limit). Target: within 10x.
2. Directions tested per second on ~20k faces at 256 x 256: Spot (23k faces,
   castable nowhere: the test stops at the first overlap) and a sphere of
   20k faces (castable everywhere: every pixel rasterized). Anchor: seed 002
   §3.1, 1,040 directions/s at 20,676 faces on a 2004 GPU, 256 x 256 buffer.
   Target: at least 1,000 directions/s.
3. Optimal directions for a fixed plane on Spot, next to seed 000 Table 1
   (0.0529 s on a 14k-vertex bunny, 2012 iMac).
4. The optimal plane of every closed mesh in ../shared/meshes: its energy,
   violating area fraction and search time.

    .venv/bin/python benchmarks/castability.py [--meshes ../shared/meshes]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np
import trimesh

from kernel.casting.analysis.castability import CastState, energy_and_gradient
from kernel.casting.analysis.search import optimal_directions, optimal_plane, sphere_directions
from kernel.mesh.io import MeshError, read_mesh
from kernel.casting.analysis.visibility import DEFAULT_RESOLUTION, DirectionTester

SEED_002_DIRECTIONS_PER_SECOND = 1040.0
SEED_000_OPTIMAL_DIRECTIONS_SECONDS = 0.0529


def median_seconds(work, repeat: int = 5) -> float:
    """Median wall time of ``work()`` over ``repeat`` runs, seconds."""
    samples = []
    for _ in range(repeat):
        start = time.perf_counter()
        work()
        samples.append(time.perf_counter() - start)
    return statistics.median(samples)


def energy_benchmark(spot: trimesh.Trimesh) -> None:
    fine = spot.subdivide()
    vertices, faces = np.ascontiguousarray(fine.vertices), np.ascontiguousarray(fine.faces)
    state = CastState(vertices, faces, (0, 1, 0), float(vertices[:, 1].mean()), (0.1, 1, 0), (0, -1, 0.1), 0.02)
    read_pass = median_seconds(lambda: vertices[faces].sum())
    energy = median_seconds(lambda: energy_and_gradient(state))
    print(f"1. energy + gradient, {len(faces)} faces: {energy * 1e3:.1f} ms; one read pass {read_pass * 1e3:.2f} ms; "
          f"ratio {energy / read_pass:.1f}x (target <= 10x)")


def directions_benchmark(spot: trimesh.Trimesh) -> None:
    sphere = trimesh.creation.icosphere(subdivisions=5)  # 20,480 faces
    directions = sphere_directions(1000)
    for label, mesh in (("Spot, castable nowhere", spot), ("sphere, castable everywhere", sphere)):
        tester = DirectionTester(mesh.vertices, mesh.faces, DEFAULT_RESOLUTION)
        tester.is_castable(directions[0])  # compile
        tester.castable_directions(directions[:2])  # compile the parallel batch
        for mode, work in (
            ("one by one", lambda: [tester.is_castable(direction) for direction in directions]),
            ("batch, all cores", lambda: tester.castable_directions(directions)),
        ):
            rate = len(directions) / median_seconds(work, repeat=3)
            print(f"2. {label}, {len(mesh.faces)} faces, {DEFAULT_RESOLUTION}x{DEFAULT_RESOLUTION}, {mode}: {rate:.0f} directions/s; "
                  f"seed 002 GPU (published): {SEED_002_DIRECTIONS_PER_SECOND:.0f}/s; ratio {rate / SEED_002_DIRECTIONS_PER_SECOND:.2f}")


def optimal_directions_benchmark(spot: trimesh.Trimesh) -> None:
    state = CastState(spot.vertices, spot.faces, (0, 1, 0), float(spot.vertices[:, 1].mean()), (0, 1, 0), (0, -1, 0))
    seconds = median_seconds(lambda: optimal_directions(state), repeat=3)
    print(f"3. optimal directions, Spot ({len(spot.vertices)} vertices): {seconds:.3f} s; "
          f"seed 000 Table 1 (published, 14k-vertex bunny): {SEED_000_OPTIMAL_DIRECTIONS_SECONDS} s; "
          f"ratio {seconds / SEED_000_OPTIMAL_DIRECTIONS_SECONDS:.1f}x")


def shared_meshes_table(meshes: Path) -> None:
    print("4. optimal plane of every closed shared mesh (energy mm^2, violating area, time)")
    for path in sorted(meshes.glob("*/*.obj")):
        try:
            mesh = read_mesh(path)
        except MeshError as err:
            print(f"   {path.name:28s} skipped: {err}")
            continue
        start = time.perf_counter()
        result = optimal_plane(mesh.vertices, mesh.faces)
        seconds = time.perf_counter() - start
        print(f"   {path.name:28s} {len(mesh.faces):6d} faces  E = {result.energy:10.4g}  "
              f"violating {100 * result.violating_area_fraction:6.2f} %  {seconds:5.1f} s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    default_meshes = Path(__file__).resolve().parents[2] / "shared" / "meshes"
    parser.add_argument("--meshes", type=Path, default=default_meshes, help="the shared meshes folder")
    arguments = parser.parse_args()
    spot = read_mesh(arguments.meshes / "spot" / "spot.obj")
    energy_benchmark(spot)
    directions_benchmark(spot)
    optimal_directions_benchmark(spot)
    shared_meshes_table(arguments.meshes)


if __name__ == "__main__":
    main()
