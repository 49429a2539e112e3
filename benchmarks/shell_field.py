"""Benchmark: the stress-optimal field of thesis 003 §3.6 against triangle count.

Times, in one run on this machine, the field stage of :mod:`kernel.reinforcement.cross_field`
on two families of shells of about 1k, 2.5k, 5k and 10k triangles:

  - a 100 x 100 mm plate clamped along its left edge (two columns of
    vertices) under a uniform out-of-plane load (bending, h = 1 mm);
  - an open tube (radius 20 mm, height 100 mm) fixed at its bottom ring with
    a lateral load on its top ring (membrane and bending, h = 1 mm);

and prints for each: the wall time of :func:`optimize_strain_field`
(operators, cone program assembly and Clarabel), Clarabel's own solve time
and iterations, the salient share, the completion of the cross-field
(lagrange) and the whole stage, then Clarabel's time with faer in place
of QDLDL for the KKT factorization. The peer is the same cone program with the
strains substituted into the cones (no per-triangle strain variables), solved
by the same Clarabel settings in the same run, with the ratio of the two and
the relative difference of their optima (up to 5k triangles; ``--peer-all``
for 10k as well).

Next to it: thesis Table 3.1's t_solve, 1.7-80 s for 2k-11k triangles (e.g.
Shelf 2,400 triangles 1.66 s, Bowl 4,779 12.4 s, Pipe 10,409 80.2 s). That
column times the whole pipeline (field, quadrangulation, and the k
local-global iterations of the cell optimization) with MOSEK on the authors'
machine, of which the field solve is one part; it is not a like-for-like
peer. This machine has 2 shared cores: the same solve varied by up to 40 %
between runs while other jobs ran.
Printed figures, not a test.

    .venv/bin/python benchmarks/shell_field.py [--peer-all]
"""

from __future__ import annotations

import argparse
import time

import clarabel
import numpy as np
from scipy.sparse import csr_matrix, csc_matrix, vstack

from kernel.reinforcement.cross_field import (
    solver_settings,
    complete_cross_field,
    field_problem_operators,
    optimize_strain_field,
    salient_faces,
    strain_directions,
)

THICKNESS = 1.0
"""mm, the h of (3.11) for every benchmark shell."""
TABLE_3_1 = "Table 3.1 t_solve (whole pipeline, MOSEK): 1.7-80 s for 2k-11k triangles"


def plate(cells: int, size: float = 100.0):
    """A size x size mm grid of cells x cells split quads in z = 0, clamped along x <= one cell, loaded in -z."""
    xs, ys = np.meshgrid(np.linspace(0, size, cells + 1), np.linspace(0, size, cells + 1), indexing="ij")
    vertices = np.c_[xs.ravel(), ys.ravel(), np.zeros(xs.size)]
    index = np.arange(xs.size).reshape(xs.shape)
    corner, right = index[:-1, :-1].ravel(), index[1:, :-1].ravel()
    up, diagonal = index[:-1, 1:].ravel(), index[1:, 1:].ravel()
    faces = np.concatenate([np.c_[corner, right, diagonal], np.c_[corner, diagonal, up]])
    fixed = np.flatnonzero(vertices[:, 0] <= size / cells + 1e-9)
    forces = np.zeros_like(vertices)
    forces[:, 2] = -10.0 / len(vertices)
    return vertices, faces, fixed, forces


def tube(around: int, along: int, radius: float = 20.0, height: float = 100.0):
    """An open tube about z, fixed at z = 0, with 10 N along x spread over its top ring."""
    angles = 2 * np.pi * np.arange(around) / around
    heights = np.linspace(0, height, along + 1)
    vertices = np.stack(
        [np.tile(radius * np.cos(angles), along + 1), np.tile(radius * np.sin(angles), along + 1), np.repeat(heights, around)], axis=1
    )
    level, step = np.meshgrid(np.arange(along), np.arange(around), indexing="ij")
    a = (level * around + step).ravel()
    b = (level * around + (step + 1) % around).ravel()
    faces = np.concatenate([np.c_[a, b, b + around], np.c_[a, b + around, a + around]])
    fixed = np.flatnonzero(vertices[:, 2] == 0)
    forces = np.zeros_like(vertices)
    forces[vertices[:, 2] == height, 0] = 10.0 / around
    return vertices, faces, fixed, forces


def substituted_solve(vertices, faces, fixed, forces, thickness) -> tuple[float, float, int]:
    """The peer: (3.14) with B u substituted into the cones; (f.u, solve time s, iterations).

    Same scaling as :func:`optimize_strain_field` (displacements over the
    bounding-box diagonal, forces over the sum of their magnitudes, eps_0 = 1).
    """
    operators = field_problem_operators(vertices, faces)
    free = np.ones(len(vertices), dtype=bool)
    free[fixed] = False
    columns = (3 * np.flatnonzero(free)[:, None] + np.arange(3)).reshape(-1)
    length = float(np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0)))
    load_scale = float(np.linalg.norm(forces, axis=1).sum())
    half = 0.5 * thickness
    strain = (length * vstack([operators.tensile + half * operators.bending, operators.tensile - half * operators.bending], format="csr"))[:, columns]
    groups = strain.shape[0] // 3
    # Rows (1 - a, b, c), (1 + a, b, c) of every group as s = b - A x: A = sign * strain row.
    rows = (6 * np.arange(groups)[:, None] + np.arange(6)).reshape(-1)
    sources = (3 * np.arange(groups)[:, None] + np.array([0, 1, 2, 0, 1, 2])).reshape(-1)
    signs = np.tile([1.0, -1, -1, -1, -1, -1], groups)
    selection = csr_matrix((signs, (rows, sources)), shape=(6 * groups, 3 * groups))
    constraint = (selection @ strain).tocsc()
    offsets = np.zeros(6 * groups)
    offsets[::3] = 1.0
    load = forces.reshape(-1)[columns] / load_scale
    cones = [clarabel.SecondOrderConeT(3)] * (2 * groups)
    solver = clarabel.DefaultSolver(csc_matrix((len(columns), len(columns))), -load, constraint, offsets, cones, solver_settings())
    solution = solver.solve()
    objective = float(forces.reshape(-1)[columns] @ (length * np.asarray(solution.x)))
    return objective, float(solution.solve_time), int(solution.iterations)


def run(name: str, mesh, peer: bool) -> None:
    vertices, faces, fixed, forces = mesh
    start = time.perf_counter()
    field = optimize_strain_field(vertices, faces, fixed, forces, THICKNESS)
    field_wall = time.perf_counter() - start
    start = time.perf_counter()
    salient = salient_faces(field)
    complete_cross_field(vertices, faces, strain_directions(field), salient)
    completion = time.perf_counter() - start
    line = (
        f"  {name:<6} {len(faces):>6} triangles: field {field_wall:6.2f} s (Clarabel {field.solve_time:6.2f} s, "
        f"{field.iterations:>2} iterations, {field.status}), salient {100 * salient.mean():4.1f} %, "
        f"completion {completion:5.2f} s, stage {field_wall + completion:6.2f} s"
    )
    faer = solver_settings()
    faer.direct_solve_method = "faer"
    with_faer = optimize_strain_field(vertices, faces, fixed, forces, THICKNESS, settings=faer)
    line += f"\n           faer instead of QDLDL: Clarabel {with_faer.solve_time:6.2f} s, {with_faer.iterations:>2} iterations"
    if peer:
        objective, seconds, iterations = substituted_solve(vertices, faces, fixed, forces, THICKNESS)
        line += (
            f"\n           substituted peer: Clarabel {seconds:6.2f} s, {iterations:>2} iterations; "
            f"peer / ours {seconds / field.solve_time:4.1f}x; optima differ by {abs(objective / field.objective - 1):.1e}"
        )
    print(line, flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--peer-all", action="store_true", help="also solve the substituted peer at 10k triangles (slow)")
    arguments = parser.parse_args()
    print(f"stress-optimal field (thesis 003 §3.6), h = {THICKNESS} mm, Clarabel {clarabel.__version__}, QDLDL")
    print(f"  {TABLE_3_1}")
    sizes = [(23, (32, 16)), (36, (50, 25)), (50, (72, 35)), (71, (100, 50))]
    for index, (cells, (around, along)) in enumerate(sizes):
        peer = arguments.peer_all or index < len(sizes) - 1
        run("plate", plate(cells), peer)
        run("tube", tube(around, along), peer)


if __name__ == "__main__":
    main()
