"""The ``fabkernel ribs`` command: a shell reinforced by optimized ribs (thesis 003 ch. 3), to STEP, STL and 3MF.

    fabkernel ribs shelf.stl --support plane:0,0,0,1,0,0,0.01 --support plane:80,0,0,1,0,0,0.01 \\
        --load area:0.0066,0,0,-1 --shell-thickness 0.5 --max-thickness 4 --cell-size 8 \\
        -o shelf_ribs.step -o shelf_ribs.stl

The supports (``--support``) and loads (``--load``) are named by the forms of
:data:`SELECTOR_HELP`, the help's epilog. It writes the solids by suffix, the
field, design and volume pictures and a JSON report next to the first output
(:mod:`kernel.shell_ribs`). The handler imports the pipeline when it runs.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from kernel.cli.command import held_interrupts
from kernel.cli.options import number
from kernel.cli.paths import check_inputs, check_outputs, referenced_files
from kernel.reinforcement.settings import PLACEMENTS, PRINTABLE_WALL, SOLID_SUFFIXES, CellSettings, Material

if TYPE_CHECKING:
    from kernel.shell_ribs import ShellProblem

SELECTOR_HELP = """Supports (``--support``, repeat to add):
  ``boundary``                      every boundary vertex
  ``loop:x,y,z``                    the boundary loop nearest to the point
  ``plane:px,py,pz,nx,ny,nz,tol``   vertices within tol mm of the plane
  ``file:PATH``                     vertex indices, whitespace-separated

Loads (``--load``, repeat to add):
  ``area:p,dx,dy,dz``               p N/mm^2 over the surface along (dx, dy, dz)
  ``pressure:p``                    p N/mm^2 along the vertex normals
  ``gravity:density,thickness``     the weight of a layer (kg/m^3, mm)
  ``point:x,y,z,fx,fy,fz``          a force (N) at the vertex nearest to the point
  ``file:PATH``                     one "fx fy fz" line (N) per vertex"""
"""The forms of ``--support`` and ``--load``, shown under ``fabkernel ribs --help``."""


def add_ribs_parser(commands, common: argparse.ArgumentParser) -> None:
    """Add ``ribs`` to the ``fabkernel`` sub-commands; ``common`` is the parent parser of the
    options every command takes (``--force``, ``--quiet``, ``--json``)."""
    ribs = commands.add_parser("ribs", help="reinforce a shell with stress-optimized ribs (STEP, STL, 3MF, pictures)",
                               parents=[common],
                               description="Reinforce a shell with stress-optimized ribs (thesis 003 ch. 3): the solid "
                               "as STEP, STL or 3MF, the field, design and volume pictures and a JSON report.",
                               epilog=SELECTOR_HELP,
                               formatter_class=argparse.RawDescriptionHelpFormatter)
    ribs.add_argument("mesh", type=Path, help="shell surface, open or closed: .obj .stl .ply .off .3mf (mm)")
    ribs.add_argument("-o", "--output", type=Path, action="append",
                      help="solid to write, by suffix: .step .stl .3mf; repeat (default: <mesh stem>_ribs.step)")
    ribs.add_argument("--support", action="append", required=True, metavar="SELECTOR", help="supported vertices; repeat")
    ribs.add_argument("--load", action="append", metavar="SPEC", help="loads; repeat (none: an empty reinforcement)")
    ribs.add_argument("--shell-thickness", type=number("shell_thickness"), default=1.0, help="h_s, the kept shell [mm] (default: 1)")
    ribs.add_argument("--max-thickness", type=number("max_thickness"), required=True, help="h_max, the tallest rib [mm]")
    ribs.add_argument("--min-thickness", type=number("min_thickness"), default=0.0, help="the lowest rib [mm] (default: 0)")
    ribs.add_argument("--cell-size", type=number("cell_size"), required=True, help="H, the rib spacing [mm]")
    ribs.add_argument("--youngs-modulus", type=number("youngs_modulus"), default=Material().youngs_modulus,
                      help=f"E [MPa] (default: {Material().youngs_modulus:g}, PLA)")
    ribs.add_argument("--allowed-stress", type=number("allowed_stress"), default=Material().allowed_stress,
                      help=f"sigma_0 [MPa] (default: {Material().allowed_stress:g})")
    ribs.add_argument("--min-feature", type=number("min_feature"), default=PRINTABLE_WALL,
                      help=f"nothing thinner than this in the solid [mm] (default: {PRINTABLE_WALL:g}, one nozzle "
                      "line; 0 writes the design as optimized, with its micrometre traces)")
    ribs.add_argument("--placement", choices=PLACEMENTS, default="auto",
                      help="ribs standing on the shell, centered across it (half beyond each face), or auto: "
                      "centered where they work mostly in tension (default: auto)")
    ribs.add_argument("--iterations", type=int, default=CellSettings().iterations,
                      help=f"local-global iterations at most (default: {CellSettings().iterations})")
    ribs.set_defaults(handler=run_ribs)


def _floats(text: str, count: int | None, what: str) -> np.ndarray:
    """The comma-separated numbers of ``text``; ValueError naming ``what`` unless there are ``count``."""
    try:
        values = np.array([float(item) for item in text.split(",")])
    except ValueError as err:
        raise ValueError(f"{what} {text!r}: expected comma-separated numbers") from err
    if count is not None and len(values) != count or not np.all(np.isfinite(values)):
        raise ValueError(f"{what} {text!r}: expected {count} finite numbers")
    return values


def parse_support(text: str, vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(k,) int: the vertices a ``--support`` selector names."""
    from kernel.shell_ribs import boundary_loop_vertices, vertices_near_plane

    kind, _, rest = text.partition(":")
    if kind == "boundary" and not rest:
        return boundary_loop_vertices(vertices, faces)
    if kind == "loop":
        return boundary_loop_vertices(vertices, faces, near=_floats(rest, 3, "support loop"))
    if kind == "plane":
        values = _floats(rest, 7, "support plane")
        return vertices_near_plane(vertices, values[:3], values[3:6], values[6])
    if kind == "file":
        indices = _read_numbers(rest, "support file", "vertex indices (whole numbers), whitespace-separated", int)
        if indices.size and (indices.min() < 0 or indices.max() >= len(vertices)):
            raise ValueError(f"support file {rest}: indices must be in 0..{len(vertices) - 1}, the vertices of the mesh")
        return indices.reshape(-1)
    raise ValueError(f"support {text!r}: use boundary, loop:x,y,z, plane:px,py,pz,nx,ny,nz,tol or file:PATH")


def _read_numbers(path: str, what: str, expected: str, kind: type) -> np.ndarray:
    """The numbers of the text file ``path``, one row per line; ValueError naming ``what`` and ``expected``."""
    try:
        rows = [[kind(item) for item in line.split()] for line in Path(path).read_text().splitlines() if line.strip()]
    except OSError as err:
        raise ValueError(f"{what} {path}: can't be read ({err.strerror}); it must hold {expected}") from None
    except (ValueError, UnicodeDecodeError) as err:
        bad = str(err).split(": ")[-1] if isinstance(err, ValueError) else "binary data"
        raise ValueError(f"{what} {path}: {bad} is not a {'whole ' if kind is int else ''}number; it must hold {expected}") from None
    if kind is float and not all(map(np.isfinite, (value for row in rows for value in row))):
        raise ValueError(f"{what} {path}: holds NaN or infinite values; it must hold finite numbers, {expected}")
    if kind is int:
        return np.array([value for row in rows for value in row], dtype=np.int64)
    if len({len(row) for row in rows}) > 1:
        raise ValueError(f"{what} {path}: lines of different lengths; it must hold {expected}")
    return np.array(rows, dtype=float).reshape(len(rows), -1) if rows else np.zeros((0, 3))


def parse_load(text: str, vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(n, 3) float, N: the per-vertex forces a ``--load`` spec names."""
    from kernel.shell_ribs import area_load, gravity_load, point_load

    kind, _, rest = text.partition(":")
    if kind == "area":
        values = _floats(rest, 4, "load area")
        return area_load(vertices, faces, values[0], values[1:])
    if kind == "pressure":
        return area_load(vertices, faces, _floats(rest, 1, "load pressure")[0])
    if kind == "gravity":
        density, thickness = _floats(rest, 2, "load gravity")
        return gravity_load(vertices, faces, density, thickness)
    if kind == "point":
        values = _floats(rest, 6, "load point")
        return point_load(vertices, values[:3], values[3:])
    if kind == "file":
        forces = _read_numbers(rest, "load file", "one 'fx fy fz' line (N) per vertex", float)
        if forces.ndim == 1 and forces.size == 3:
            forces = forces.reshape(1, 3)
        if forces.shape != vertices.shape:
            raise ValueError(f"load file {rest}: needs one 'fx fy fz' line per vertex ({len(vertices)}), got {forces.shape}")
        return forces
    raise ValueError(f"load {text!r}: use area:p,dx,dy,dz, pressure:p, gravity:density,thickness, point:x,y,z,fx,fy,fz or file:PATH")


def problem_from_arguments(arguments: argparse.Namespace) -> ShellProblem:
    """The :class:`ShellProblem` the command line describes, with ``--min-feature`` checked against it."""
    with held_interrupts():
        from kernel.mesh.io import read_surface
        from kernel.shell_ribs import ShellProblem, check_min_feature

    surface = read_surface(arguments.mesh)
    vertices, faces = np.asarray(surface.vertices), np.asarray(surface.faces)
    supports = np.unique(np.concatenate([parse_support(text, vertices, faces) for text in arguments.support]))
    loads = sum((parse_load(text, vertices, faces) for text in arguments.load or []), np.zeros_like(vertices))
    material = Material(arguments.youngs_modulus, arguments.allowed_stress)
    problem = ShellProblem(vertices, faces, arguments.shell_thickness, arguments.max_thickness, supports, loads,
                           arguments.cell_size, material, arguments.min_thickness)
    check_min_feature(arguments.min_feature, problem.max_thickness, problem.cell_size)
    return problem


def _outputs(arguments: argparse.Namespace) -> list[Path]:
    """The solids to write, checked (with every other file written and read) before any work."""
    with held_interrupts():
        from kernel.mesh.io import MESH_SUFFIXES
        from kernel.shell_ribs import reinforcement_files
    outputs = arguments.output or [Path(f"{arguments.mesh.stem}_ribs.step")]
    for path in outputs:
        if path.suffix.lower() not in SOLID_SUFFIXES:
            raise ValueError(f"output {path}: unknown format {path.suffix!r}; use one of {', '.join(SOLID_SUFFIXES)}")
    if arguments.mesh.suffix.lower() not in MESH_SUFFIXES:
        raise ValueError(f"{arguments.mesh}: unknown format; use one of {', '.join(MESH_SUFFIXES)}")
    inputs = referenced_files(arguments)
    check_inputs(inputs)
    check_outputs(reinforcement_files(outputs), inputs, arguments.force)
    return outputs


def run_ribs(arguments: argparse.Namespace) -> int:
    """Run ``fabkernel ribs``; the exit status. ``arguments.reporter`` is the :class:`kernel.cli.progress.Reporter`."""
    from kernel.core.optional import require_extra

    reporter = arguments.reporter
    require_extra("ribs")
    outputs = _outputs(arguments)
    problem = problem_from_arguments(arguments)
    with held_interrupts():
        from kernel.shell_ribs import reinforce, write_reinforcement
    result = reinforce(problem, CellSettings(iterations=arguments.iterations), progress=reporter.progress)
    design = result.design
    reporter.progress(0, 1, "writing")
    written, report = write_reinforcement(result, outputs, arguments.min_feature, arguments.placement)
    reporter.say(f"ribs {design.volume:.6g} mm^3 on a {problem.shell_thickness:g} mm shell, {report['placement']}; largest stress "
                 f"{design.max_stress_ratio:.4f} sigma_0; {report['network']['cells']} cells; {result.total_seconds:.1f} s")
    if arguments.min_feature > 0:
        added = report["added_by_min_feature_mm3"]
        reporter.say(f"the {arguments.min_feature:g} mm minimum wall adds {added:.4g} mm^3 to the optimized ribs")
        if added > design.volume:
            reporter.say("note: the printable walls outweigh the optimized ribs, so a plain shell of the same weight may "
                         "be stiffer (benchmarks/shell_ribs.py compares the two)")
    if design.overloaded:
        reporter.say(f"warning: {design.overloaded} blocks stay over the allowed stress: their cells are full at the "
                     "largest thickness; raise --max-thickness or lower the load")
    for path in written:
        reporter.say(str(path))
    reporter.result(report)
    return 0
