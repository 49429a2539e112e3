"""Benchmark: the first elastoplastic step of the castability deformation on Spot.

Times, in one run on this machine, on ``../shared/meshes/spot/spot.obj``
(11,533 vertices after merging) at its optimal cut plane:

  - the tetrahedral mesh (fTetWild through pytetwild), for scale;
  - the first elastoplastic step: one ARAP run with injected rotations
    from the undeformed pose until it stops making progress
    (:func:`kernel.casting.deformation.deform.make_castable` with ``max_runs=1``, less the
    directions search and post-processing, which are timed apart);
  - the removal-direction optimization of one step (seed 000 Table 1's
    "1st directions" column);
  - the same first step with an unfactored sparse solve (SuperLU factoring
    the system again) in every global step, and the ratio of the two;

next to seed 000 Table 1 (2012 iMac): first ARAP step 2.62 s for a
14,290-vertex bunny, 1.85 s for a 4,290-vertex dragon, 41.3 s for a
7,234-vertex hand. Target: at most 0.5 s on the 2 cores here.

With ``--end-to-end`` it also runs spot, fish, goathead and hand_closed to
the end with default settings and no pins (:func:`kernel.casting.deformation.job.deform_to_castable`,
optimal plane) and prints, for each, whether it became castable at
tau = 0.02, the runs, the time, the two-sided Hausdorff distance over the
bounding-box diagonal beside seed 000 Table C.2 (Spot 0.297, fish 1.032 and
0.108), and whether the mold built from it passes the demolding proof.

Table C.2's values are read as they are captioned, the distance divided by
the diagonal: a plain ratio. Read as per cent, Spot's 0.297 would be 0.008
units on a 1.8-unit cow, a change no picture shows, where Fig. 17 says "the
shapes undergo large deformations"; and the paper's other designs (hand 0.10
and 0.16, fox ring 0.076, lion 0.073, armadillo 0.20) sit where ours do.
The fish's 1.032 exceeds the diagonal, which only a design that moved as a
whole (no rigid alignment before the distance) can reach.
Printed figures, not a test.

    .venv/bin/python benchmarks/deform.py [--end-to-end]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from scipy.sparse.linalg import spsolve

from kernel.casting.analysis.search import best_state, optimal_directions
from kernel.casting.deformation.arap import ARAPSolver, cotangent_weights
from kernel.casting.deformation.deform import TetrahedralCast, _run, _surface_state
from kernel.casting.deformation.job import deform_to_castable
from kernel.casting.deformation.rotation_smoothing import face_neighbours
from kernel.casting.deformation.settings import DeformSettings
from kernel.casting.mold.box import build_mold
from kernel.casting.mold.demolding import mold_demolding
from kernel.mesh.io import read_mesh
from kernel.mesh.tetrahedra import tetrahedralize

MESHES = Path(__file__).resolve().parents[2] / "shared" / "meshes"
SPOT = MESHES / "spot" / "spot.obj"
TARGET_SECONDS = 0.5
SHARED_SCALE = 50.0
"""mm per unit of the shared meshes' files (Spot is about 1.8 units tall)."""
TABLE_C2 = {"spot": (0.297,), "fish": (1.032, 0.108), "goathead": (), "hand_closed": ()}
"""Seed 000 Table C.2's Hausdorff distances over the diagonal, each design's (goat head and this hand are not in it)."""


def _against_table(stem: str, relative: float) -> str:
    """Our relative Hausdorff distance beside Table C.2's values for the mesh, and whether it is within the smallest."""
    paper = TABLE_C2[stem]
    if not paper:
        return "not in Table C.2"
    listed = " / ".join(f"{value:.3f}" for value in paper)
    return f"Table C.2 {listed}: {'within' if relative <= min(paper) else 'ABOVE'} the smallest"


class _Unfactored:
    """A system solved from scratch at every call (the peer of a kept factorization)."""

    def __init__(self, matrix):
        self.matrix = matrix

    def solve(self, right: np.ndarray) -> np.ndarray:
        return np.reshape(spsolve(self.matrix, right), right.shape)


class UnfactoredARAPSolver(ARAPSolver):
    """:class:`ARAPSolver` whose global step solves its systems unfactored."""

    def _factor(self, fixed: np.ndarray):
        free = np.setdiff1d(np.arange(len(self.rest)), fixed)
        return free, fixed, _Unfactored(self.laplacian[free][:, free].tocsc())


def end_to_end() -> None:
    """Each shared mesh (files in units of about 50 mm, scaled to mm) to a castable
    state and, when it is castable, to a mold proven to open."""
    for name in ("spot/spot.obj", "fish/fish.obj", "goathead/goathead.obj", "hand/hand_closed.obj"):
        mesh = read_mesh(MESHES / name)
        start = time.perf_counter()
        job = deform_to_castable(mesh.vertices * SHARED_SCALE, mesh.faces)
        elapsed = time.perf_counter() - start
        stem = Path(name).stem
        print(f"  {stem}: castable {job.deformation.castable} (energy {job.deformation.energy:.3g} at tau 0.02), "
              f"{job.deformation.runs} runs, {elapsed:.0f} s, Hausdorff / diagonal {job.relative_hausdorff:.3f} "
              f"({_against_table(stem, job.relative_hausdorff)}), volume {100 * job.volume_change:+.2f} %")
        for limitation in job.deformation.limitations:
            print(f"    limitation: {limitation}")
        if job.deformation.castable:
            traces = mold_demolding(build_mold(job.deformation.state))
            worst = max(trace.largest_interference for trace in traces.values())
            print(f"    mold: demolding proof {'clear' if all(trace.clear for trace in traces.values()) else 'FAILED'} "
                  f"(largest interference {worst:.3g} mm^3)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--end-to-end", action="store_true", help="also run four shared meshes to the end (minutes)")
    arguments = parser.parse_args()
    mesh = read_mesh(SPOT)
    state = best_state(mesh.vertices, mesh.faces).state
    start = time.perf_counter()
    tets = tetrahedralize(mesh.vertices, mesh.faces)
    meshing = time.perf_counter() - start
    cast = TetrahedralCast(tets.vertices, tets.tets, tets.boundary_faces, tets.boundary_tets)
    settings = DeformSettings()
    start = time.perf_counter()
    surface = optimal_directions(_surface_state(cast, cast.vertices, state)).state
    directions = time.perf_counter() - start
    normal = surface.plane_normal
    helper = np.eye(3)[int(np.argmin(np.abs(normal)))]
    across = np.cross(normal, helper)
    across /= np.linalg.norm(across)
    frame = np.array([across, np.cross(normal, across), normal])
    neighbours = face_neighbours(cast.tets)
    start = time.perf_counter()
    solver = ARAPSolver(cast.vertices, cast.tets, cotangent_weights(cast.vertices, cast.tets), frame, surface.plane_offset)
    factoring = time.perf_counter() - start
    _run(solver, cast, cast.vertices, surface, neighbours, settings)  # compiles the numba kernels (cached on disk)
    start = time.perf_counter()
    _, energies = _run(solver, cast, cast.vertices, surface, neighbours, settings)
    step = time.perf_counter() - start
    unfactored = UnfactoredARAPSolver(cast.vertices, cast.tets, cotangent_weights(cast.vertices, cast.tets), frame, surface.plane_offset)
    start = time.perf_counter()
    _, unfactored_energies = _run(unfactored, cast, cast.vertices, surface, neighbours, settings)
    unfactored_step = time.perf_counter() - start
    print(f"spot.obj: {len(mesh.vertices)} vertices; {len(tets.vertices)} tetrahedral-mesh vertices, {len(tets.tets)} tetrahedra ({meshing:.1f} s fTetWild)")
    print(f"  weights and factorization (once): {factoring:.3f} s")
    print(f"  first elastoplastic step: {step:.3f} s for {len(energies)} local-global iterations "
          f"({1000 * step / len(energies):.1f} ms each; seed 000 Table 1: bunny 2.62 s, dragon 1.85 s, hand 41.3 s); "
          f"target <= {TARGET_SECONDS} s: {'met' if step <= TARGET_SECONDS else 'NOT met'}")
    print(f"  the same step, unfactored sparse solve in every global step: {unfactored_step:.3f} s for "
          f"{len(unfactored_energies)} iterations; unfactored / factored: {unfactored_step / step:.1f}x")
    print(f"  directions of one step: {directions:.3f} s (Table 1: bunny 0.0529 s)")
    if arguments.end_to_end:
        end_to_end()


if __name__ == "__main__":
    main()
