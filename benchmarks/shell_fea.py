"""Benchmark: optimized ribs against a plain shell of the same weight, by an independent FEA (thesis 003 Table 3.2).

For each sample (:mod:`kernel.shell_samples`), in one run: the pipeline
(:func:`kernel.shell_reinforce.reinforce`), the reinforced solid as a mesh
(:func:`kernel.rib_mesh.rib_solid_mesh`), and a constant-thickness shell of
the same volume on the same surface (:func:`kernel.solid_fea.equal_volume_slab`,
on the ribs' side). Both are tet-meshed by fTetWild and solved by
scikit-fem with quadratic tetrahedra (:func:`kernel.solid_fea.linear_elastic_compliance`)
under the same supports (the solid's nodes within ``radius`` of the
problem's supported vertices) and the same loads (the problem's vertex
forces, spread over equal patches). Printed: both compliances ``c = f.u``,
``c_eq / c`` beside Table 3.2 (shelf 7.25, spoon 18.6, bowl 4.44, leaf 1.11,
vase 1.95), the DOF counts and times. Targets: at least 3 for the shelf, at
least 1 for every sample.

    .venv/bin/python benchmarks/shell_fea.py [--edge MM] [--samples shelf bowl ...]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from kernel import shell_samples
from kernel.rib_mesh import rib_solid_mesh
from kernel.shell_reinforce import reinforce
from kernel.solid_fea import equal_volume_slab, linear_elastic_compliance

TABLE_3_2 = {"shelf": 7.252, "bowl": 4.437}
"""Thesis Table 3.2's c_eq / c for the models we have samples of."""
SAMPLES = {"shelf": shell_samples.shelf, "cantilever": shell_samples.cantilever_plate,
           "bowl": shell_samples.bowl, "pipe": shell_samples.pipe}
POISSON_RATIO = 0.35
"""PLA's, about."""


def compliance_ratio(problem, result, edge_length: float):
    """(c_eq / c, the reinforced solid's FeaResult, the plain shell's FeaResult)."""
    solid = rib_solid_mesh(problem, result.network, result.design)
    slab_vertices, slab_faces = equal_volume_slab(problem.vertices, problem.faces, solid.volume, side="front")
    supported = problem.vertices[problem.supports]
    radius = 0.5 * edge_length + problem.shell_thickness
    loaded = np.flatnonzero(np.any(problem.free_loads != 0, axis=1))
    loads = (problem.vertices[loaded], problem.free_loads[loaded])
    common = dict(fixed=(supported, radius), loads=loads, youngs_modulus=problem.material.youngs_modulus,
                  poisson_ratio=POISSON_RATIO, edge_length=edge_length, load_radius=edge_length)
    ours = linear_elastic_compliance(solid.vertices, solid.faces, **common)
    plain = linear_elastic_compliance(slab_vertices, slab_faces, **common)
    return plain.compliance / ours.compliance, ours, plain


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--edge", type=float, default=1.0, help="tet edge length, mm (default 1)")
    parser.add_argument("--samples", nargs="+", default=["shelf", "bowl", "cantilever"], choices=sorted(SAMPLES))
    arguments = parser.parse_args()
    for name in arguments.samples:
        problem = SAMPLES[name]()
        start = time.perf_counter()
        result = reinforce(problem)
        ratio, ours, plain = compliance_ratio(problem, result, arguments.edge)
        target = 3.0 if name == "shelf" else 1.0
        paper = f"Table 3.2: {TABLE_3_2[name]:.2f}" if name in TABLE_3_2 else "not in Table 3.2"
        print(f"  {name}: ribs {result.design.volume:.0f} mm^3 on a {problem.shell_thickness:g} mm shell; "
              f"solid {ours.volume:.0f} mm^3, plain shell {plain.volume:.0f} mm^3")
        print(f"    compliance ours {ours.compliance:.4g} N mm ({ours.dof_count} DOF), plain {plain.compliance:.4g} N mm "
              f"({plain.dof_count} DOF); c_eq / c = {ratio:.2f} ({paper}; target >= {target:g}: "
              f"{'met' if ratio >= target else 'NOT met'}); {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
