"""Benchmark: rib solids (thesis 003 §3.7 "Inflation") and their independent FEA check (Table 3.2).

Part 1, construction. For the shelf and the bowl of :mod:`kernel.samples.shells`,
after :func:`kernel.reinforcement.pipeline.reinforce` (not timed here; see
``benchmarks/shell_opt.py``), in one run:

- the B-rep: the pieces (one sewn solid per rib and the slab), then the
  batched ``BRepAlgoAPI_Fuse`` of the ribs, the fuse with the slab and the
  volume check (:func:`kernel.reinforcement.fuse.fuse_checked`), against its peer,
  the same pieces fused one after another (:func:`kernel.reinforcement.fuse.fuse_one_by_one`,
  the loop CadQuery #183 warns about); both are finished and checked, and
  must give the same volume;
- the mesh: the pieces (one sweep per rib and the slab), then the one
  manifold3d ``batch_boolean`` against the same union done pairwise in a
  loop, each step evaluated (manifold3d is lazy: ``a + b`` only records the
  operation until something asks for the result);
- B-rep over mesh, and the two volumes' agreement (target 1 %).

Part 2, ``c_eq / c`` (:func:`kernel.reinforcement.fea.rib_measure.compliance_comparison`): the
reinforced solid (the mesh form, its ribs raised to the printer's
``--min-feature``, tet-meshed by fTetWild) and a constant-thickness shell of
the same volume on the same surface (prisms cut into tetrahedra), solved by
scikit-fem with quadratic tetrahedra under the same supports and loads.
Printed: both
compliances ``c = f.u``, ``c_eq / c`` beside Table 3.2 (shelf 7.25, spoon
18.6, bowl 4.44, leaf 1.11, vase 1.95), the DOF counts and times. Targets:
at least 3 for the shelf, at least 1 for every sample. Without ``--fea``
only the shelf is solved. The samples: ``shelf``, ``bowl`` (about 40 minutes
and 1M DOF at edge 1 mm), ``pipe`` (larger still), ``cantilever`` (the plate
loaded in its plane, about 6 minutes: ribs on one face are eccentric to the
load, so ``--placement auto`` centres them, :mod:`kernel.reinforcement.placement`) and
``cantilever_across`` (the same plate in bending, about 7 minutes).
``--load-scale`` makes the optimizer's ribs larger against the min feature's
walls. The bowl's 10 N asks for 132 mm^3 of ribs, below what a printer
makes: at 0.8 mm walls its solid is 2,342 mm^3 and the comparison measures
the walls, not the design (0.87, with the plain shell meshed by fTetWild).
Table 3.2's bowl holds 4,084 mm^3 of ribs (its load is not given); 200
times ours asks for 3,918 mm^3, whose solid
(6,667 mm^3) is 411k tetrahedra and 2.06M DOF at edge 1.25 mm (fTetWild 23
minutes), past SuperLU's memory here; ``--solver cholmod`` (the opt-in
``fea-large`` extra, :mod:`kernel.reinforcement.fea.solid`) solves it: c_eq / c = 1.19
(ours 4,571 N mm, plain 5,433 N mm; 38 minutes, of which fTetWild 26 and
the ribs' factorization 6; peak 20.7 GB of the machine's 23):

    .venv/bin/python benchmarks/shell_ribs.py --fea-only --fea bowl --edge 1.25 --load-scale 200 --solver cholmod

A coarser edge is no way out: on the shelf, edge 2.5 mm already overstates
c_eq / c by a third (6.03 against 4.56 at 1 mm).

    .venv/bin/python benchmarks/shell_ribs.py [--fea shelf bowl cantilever cantilever_across] [--edge MM]
        [--min-feature MM] [--load-scale K] [--placement auto|standing|centered] [--solver superlu|cholmod]
    .venv/bin/python benchmarks/shell_ribs.py --no-fea | --fea-only
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from functools import partial

from kernel.samples import shells as shell_samples
from kernel.reinforcement.brep import RIB_BREP_TOLERANCES, rib_brep_pieces
from kernel.reinforcement.fuse import finish, fuse_checked, fuse_one_by_one
from kernel.reinforcement.fea.rib_measure import compliance_comparison
from kernel.reinforcement.mesh import fuse, rib_pieces
from kernel.reinforcement.placement import rib_placement, tension_share
from kernel.reinforcement.settings import PLACEMENTS
from kernel.reinforcement.streams import rib_streams
from kernel.reinforcement.pipeline import reinforce
from kernel.reinforcement.fea.solid import SOLVERS

SAMPLES = {"shelf": shell_samples.shelf, "cantilever": shell_samples.cantilever_plate,
           "cantilever_across": partial(shell_samples.cantilever_plate, in_plane=False),
           "bowl": shell_samples.bowl, "pipe": shell_samples.pipe}
CONSTRUCTION_SAMPLES = ("shelf", "bowl")
TABLE_3_2 = {"shelf": 7.252, "bowl": 4.437, "pipe": 1.161}
"""Thesis Table 3.2's c_eq / c for the models we have samples of."""
MIN_FEATURE = 0.8
"""mm: the default smallest wall for the FEA: two 0.4 mm nozzle lines, and thick enough for fTetWild at edge 1 mm."""


def timed(function, *arguments):
    """(function(*arguments), wall seconds)."""
    start = time.perf_counter()
    value = function(*arguments)
    return value, time.perf_counter() - start


def pairwise_union(solids):
    """The peer of :func:`kernel.mesh.manifold.union`: one evaluated boolean per piece, in a loop."""
    result = solids[0]
    for solid in solids[1:]:
        result = result + solid
        result.num_vert()  # forces the evaluation of this step
    return result


def construction(name: str) -> None:
    """Time the B-rep and the mesh of one sample, each against its sequential peer, and print them."""
    problem = SAMPLES[name]()
    result = reinforce(problem)
    ribs = rib_streams(result.network, result.design, drop_traces=problem.shell_thickness > 0)
    brep_pieces, brep_pieces_seconds = timed(rib_brep_pieces, result.network, problem.shell_thickness, ribs)
    batched, batched_seconds = timed(lambda: finish(fuse_checked(brep_pieces.shell, brep_pieces.ribs,
                                                                    RIB_BREP_TOLERANCES.fuse_volume)))
    sequential, sequential_seconds = timed(lambda: finish(fuse_one_by_one(brep_pieces.solids)))
    mesh_pieces, mesh_pieces_seconds = timed(rib_pieces, problem.vertices, problem.faces, problem.shell_thickness, ribs)
    mesh, mesh_union_seconds = timed(fuse, mesh_pieces, ribs)
    pairwise, pairwise_seconds = timed(pairwise_union, mesh_pieces.solids)
    brep_seconds = brep_pieces_seconds + batched_seconds
    mesh_seconds = mesh_pieces_seconds + mesh_union_seconds
    agreement = abs(batched.volume - mesh.volume) / mesh.volume
    print(f"  {name}: {len(ribs)} ribs on {len(result.network.triangles)} network triangles; "
          f"optimizer's rib volume {result.design.volume:.1f} mm^3")
    print(f"    B-rep: pieces {brep_pieces_seconds:.2f} s + batched fuse and check {batched_seconds:.2f} s = "
          f"{brep_seconds:.2f} s; one-by-one fuse and check {sequential_seconds:.2f} s; "
          f"one-by-one / batched = {sequential_seconds / batched_seconds:.1f}x; volumes {batched.volume:.2f} and "
          f"{sequential.volume:.2f} mm^3")
    print(f"    mesh: pieces {mesh_pieces_seconds:.2f} s + batch_boolean {mesh_union_seconds:.2f} s = {mesh_seconds:.2f} s; "
          f"pairwise union {pairwise_seconds:.2f} s; pairwise / batched = {pairwise_seconds / mesh_union_seconds:.1f}x; "
          f"{mesh.bodies} body, volume {mesh.volume:.2f} mm^3 (pairwise, untrimmed: {pairwise.volume():.2f})")
    print(f"    B-rep / mesh time {brep_seconds / mesh_seconds:.1f}x; volumes agree to {100 * agreement:.3f} % "
          f"(target 1 %: {'met' if agreement <= 0.01 else 'NOT met'})")


def fea(name: str, edge_length: float, min_feature: float, load_scale: float, placement: str, solver: str) -> None:
    """Solve one sample (its loads times ``load_scale``) and its equal-volume plain shell; print c_eq / c."""
    problem = SAMPLES[name]()
    problem = replace(problem, loads=load_scale * problem.loads)
    start = time.perf_counter()
    result = reinforce(problem)
    comparison = compliance_comparison(problem, result.network, result.design, edge_length=edge_length,
                                       min_feature=min_feature, placement=placement, solver=solver)
    placed = rib_placement(result.design, problem.shell_thickness, placement)
    ours, plain, ratio = comparison.ribs, comparison.plain, comparison.ratio
    target = 3.0 if name == "shelf" else 1.0
    paper = f"Table 3.2: {TABLE_3_2[name]:.2f}" if name in TABLE_3_2 else "not in Table 3.2"
    print(f"  {name} (loads x {load_scale:g}): ribs {result.design.volume:.0f} mm^3 on a {problem.shell_thickness:g} mm shell, "
          f"{placed} (tension share {tension_share(result.design):.2f}), min feature "
          f"{min_feature:g} mm; solid {comparison.solid_volume:.0f} mm^3 (tet meshes: ours {ours.volume:.0f}, "
          f"plain {plain.volume:.0f} mm^3)")
    print(f"    compliance ours {ours.compliance:.4g} N mm ({ours.dof_count} DOF), plain {plain.compliance:.4g} N mm "
          f"({plain.dof_count} DOF); c_eq / c = {ratio:.2f} ({paper}; target >= {target:g}: "
          f"{'met' if ratio >= target else 'NOT met'}); {time.perf_counter() - start:.0f} s")
    for label, solve in (("ours", ours), ("plain", plain)):
        print(f"    {label}: " + ", ".join(f"{stage} {seconds:.0f} s" for stage, seconds in solve.seconds.items()))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fea", nargs="+", default=["shelf"], choices=sorted(SAMPLES),
                        help="samples for the FEA comparison (default: the shelf)")
    parser.add_argument("--no-fea", action="store_true", help="only time the construction")
    parser.add_argument("--fea-only", action="store_true", help="only the FEA comparison")
    parser.add_argument("--edge", type=float, default=1.0, help="tet edge length, mm (default 1)")
    parser.add_argument("--load-scale", type=float, default=1.0,
                        help="the samples' loads times this for the FEA (default 1): heavier loads give wider ribs, "
                        "which the min feature no longer dominates")
    parser.add_argument("--min-feature", type=float, default=MIN_FEATURE,
                        help=f"smallest rib wall for the FEA solid, mm (default {MIN_FEATURE:g})")
    parser.add_argument("--placement", choices=PLACEMENTS, default="auto",
                        help="where the ribs of the FEA solid sit across the shell (default auto, kernel.reinforcement.placement)")
    parser.add_argument("--solver", choices=SOLVERS, default="superlu",
                        help="direct solver (default superlu); cholmod needs the fea-large extra and solves the bowl "
                        "at --load-scale 200")
    arguments = parser.parse_args()
    if not arguments.fea_only:
        print("construction (the same pieces fused batched and one by one):")
        for name in CONSTRUCTION_SAMPLES:
            construction(name)
    if arguments.no_fea:
        return
    print(f"c_eq / c by scikit-fem P2 tetrahedra (ours meshed by fTetWild, the plain shell as prisms), "
          f"edge {arguments.edge:g} mm, solved by {arguments.solver}:")
    for name in arguments.fea:
        fea(name, arguments.edge, arguments.min_feature, arguments.load_scale, arguments.placement, arguments.solver)


if __name__ == "__main__":
    main()
