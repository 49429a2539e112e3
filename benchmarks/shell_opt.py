"""Benchmark: the rib-layout pipeline (thesis 003 ch. 3, stages 1-3) on the samples, against Table 3.1.

For the shelf (2,400 triangles), the bowl (4,704) and the pipe (10,368) of
:mod:`kernel.samples.shells` at the thesis's sizes, and the cantilever plate
(1,600), it times in one run :func:`kernel.reinforcement.pipeline.reinforce`: the
field (cone program and completion), the cell network and the cell
optimization, and prints the total next to thesis Table 3.1's ``t_solve``
for the same model (Shelf 1.663 s for 2,400 triangles, Bowl 12.354 s for
4,779, Pipe 80.226 s for 10,409; the cantilever is not in it). Target: the
total at most ``t_solve``. Table 3.1 was measured with MOSEK on the
authors' machine; this one has 2 shared cores, so runs vary by tens of per
cent. With each, the design: network size, iterations, volume, largest
stress over sigma_0, and where ``--plots DIR`` is given, the three pictures.

The field solve alone against the triangle count, with its peer, is
``benchmarks/shell_field.py``.

    .venv/bin/python benchmarks/shell_opt.py [--plots DIR]
"""

from __future__ import annotations

import argparse

from kernel.samples import shells as shell_samples
from kernel.reinforcement.pictures import write_design_plots
from kernel.reinforcement.pipeline import reinforce

TABLE_3_1 = {"shelf": (2400, 1.663), "bowl": (4779, 12.354), "pipe": (10409, 80.226)}
"""Thesis Table 3.1: triangles and t_solve (s) of the models we have samples of."""
SAMPLES = {"shelf": shell_samples.shelf, "cantilever": shell_samples.cantilever_plate,
           "bowl": shell_samples.bowl, "pipe": shell_samples.pipe}


def run(name: str, plots) -> None:
    """Time the pipeline on one sample and print its line."""
    problem = SAMPLES[name]()
    result = reinforce(problem)
    design, seconds = result.design, result.seconds
    if name in TABLE_3_1:
        triangles, thesis = TABLE_3_1[name]
        verdict = f"Table 3.1: {thesis:.3f} s for {triangles} triangles, target {'met' if result.total_seconds <= thesis else 'NOT met'}"
    else:
        verdict = "not in Table 3.1"
    print(f"  {name}: {len(problem.faces)} triangles; field {seconds['field']:.2f} s, network {seconds['network']:.2f} s, "
          f"cells {seconds['cells']:.2f} s; total {result.total_seconds:.2f} s ({verdict})")
    print(f"    network {len(result.network.cell_sizes)} cells, {len(result.network.triangles)} triangles, "
          f"{len(result.network.streams)} streams; {len(design.volume_history) - 1} iterations; ribs "
          f"{design.volume:.4g} mm^3 beside the shell's {problem.shell_thickness * design.beams.area.sum():.4g} mm^3; "
          f"largest stress {design.max_stress_ratio:.6f} sigma_0; overloaded blocks {design.overloaded}")
    if plots:
        for path in write_design_plots(plots, name, design, result.cross_field, (problem.vertices, problem.faces)):
            print(f"    wrote {path}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plots", help="directory for the field, design and volume pictures")
    arguments = parser.parse_args()
    reinforce(shell_samples.shelf(resolution=0.1))  # compile the numba loops before timing
    for name in SAMPLES:
        run(name, arguments.plots)


if __name__ == "__main__":
    main()
