"""The ``fabkernel`` command line (also ``python -m kernel``).

    fabkernel joint hinge --radius 5 --length 40 --clearance 0.3 \\
        --min-angle -90 --max-angle 90 -o hinge.step -o hinge.stl
    fabkernel analyze part.obj --plane 0,0,1,0 -o part_analysis.json
    fabkernel mold part.obj -o part_mold --wall 8 --keys 4 --cavities 2x2
    fabkernel castable part.obj -o part_castable.obj --pin 0,0,10
    fabkernel mold part.obj --deform -o part_mold
    fabkernel ribs shelf.stl --support plane:0,0,0,1,0,0,0.01 --support plane:80,0,0,1,0,0,0.01 \\
        --load area:0.0066,0,0,-1 --max-thickness 4 --cell-size 8 -o shelf_ribs.step -o shelf_ribs.stl
    fabkernel demo -o demo_out

Bad parameters print the rule they break and exit with status 2 before
anything is written; kernel or export failures exit with status 1.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import trimesh

from kernel import __version__
from kernel.booleans import GeometryError
from kernel.cast_analysis import analyze, write_pictures
from kernel.castability_search import best_state
from kernel.castable_job import deform_to_castable, write_displacement_picture
from kernel.cli_ribs import add_ribs_parser
from kernel.deform import DeformSettings
from kernel.demo import format_mold, format_ribs, format_table, run_demo, run_mold_demo, run_ribs_demo
from kernel.demolding import mold_demolding
from kernel.export import atomic_write
from kernel.joint_output import OUTPUT_SUFFIXES, check_output_paths, write_joint
from kernel.joints import JOINT_TYPES
from kernel.mesh_io import MESH_SUFFIXES, read_mesh
from kernel.mold_box import MoldBox, build_mold
from kernel.mold_output import mold_report, write_mold
from kernel.parameters import field_info
from kernel.pin_suggestions import suggested_pins
from kernel.scad import OpenScadError

EXIT_USAGE = 2
EXIT_FAILURE = 1

JOINT_COMMANDS = {"hinge": "hinge", "ball-socket": "ball_socket", "slider": "slider"}
"""Command-line joint names and the joint names of :data:`kernel.joints.JOINT_TYPES`."""


def _option(field_name: str) -> str:
    return "--" + field_name.replace("_", "-")


def _number(field_name: str):
    """argparse type that names the parameter when a value is not a number."""

    def parse(text: str) -> float:
        try:
            return float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{field_name} = {text!r}: must be a number") from None

    return parse


def _add_joint_parser(subparsers, command: str, joint_name: str) -> None:
    joint_type = JOINT_TYPES[joint_name]
    summary = (joint_type.__doc__ or "").strip().splitlines()[0]
    parser = subparsers.add_parser(command, help=summary, description=summary)
    for name, default, meta in field_info(joint_type):
        unit = f", {meta['unit']}" if meta["unit"] else ""
        shown = "unset" if default is None else default
        parser.add_argument(
            _option(name),
            dest=name,
            type=_number(name),
            default=default,
            metavar="VALUE",
            help=f"{meta['description']} [{meta['symbol'] or name}{unit}] (default: {shown})",
        )
    parser.add_argument(
        "-o",
        "--output",
        action="append",
        required=True,
        type=Path,
        help=f"file to write, format by suffix ({', '.join(OUTPUT_SUFFIXES)}); repeat for several",
    )
    parser.add_argument("--split", action="store_true", help="STL: one file per body (<stem>_A.stl, <stem>_B.stl)")
    parser.set_defaults(joint_name=joint_name, handler=_run_joint)


def _numbers(count: int, name: str):
    """argparse type for ``count`` comma-separated numbers, e.g. ``0,0,1,2.5``."""

    def parse(text: str) -> tuple[float, ...]:
        try:
            values = tuple(float(part) for part in text.split(","))
        except ValueError:
            values = ()
        if len(values) != count or not all(map(math.isfinite, values)):
            raise argparse.ArgumentTypeError(f"{name} = {text!r}: must be {count} comma-separated finite numbers")
        return values

    return parse


def _add_analyze_parser(commands) -> None:
    analyze = commands.add_parser("analyze", help="castability of a mesh for a two-piece mold (JSON report)")
    analyze.add_argument("mesh", type=Path, help="closed mesh: .obj .stl .ply .off .3mf (mm)")
    analyze.add_argument("-o", "--output", type=Path, help="report file (default: <mesh stem>_analysis.json here)")
    analyze.add_argument("--plane", type=_numbers(4, "plane"), help="cut plane nx,ny,nz,offset (n.x = offset, mm); default: the optimal plane")
    analyze.add_argument("--direction", type=_numbers(3, "direction"), action="append", help="x,y,z to test for castability; repeat; default: principal axes, the largest faces' normals and 64 sampled directions")
    analyze.add_argument("--tolerance", type=_number("tolerance"), default=0.0, help="tau of the removability condition N.d >= tau (default: 0)")
    analyze.add_argument("--exact", action="store_true", help="test the exact candidate directions of seed 002 §4.2 (parts up to 5,000 faces)")
    analyze.add_argument("--repair", action="store_true", help="fix orientation and fill small holes before analysing")
    _add_scale_argument(analyze)
    analyze.set_defaults(handler=_run_analyze)


def _whole_number(field_name: str):
    """argparse type that names the parameter when a value is not a whole number."""

    def parse(text: str) -> int:
        try:
            return int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{field_name} = {text!r}: must be a whole number") from None

    return parse


def _grid(text: str) -> tuple[int, int]:
    """argparse type for ``COLUMNSxROWS``, e.g. ``2x2``."""
    try:
        columns, rows = (int(part) for part in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"cavities = {text!r}: must be COLUMNSxROWS, e.g. 2x2") from None
    return columns, rows


MOLD_GRID_FIELDS = ("columns", "rows")
"""MoldBox fields set together by ``--cavities``."""


def _read_marks(path: Path, faces: int):
    """Importance marks per face from a file of face indices (one per line; a repeated index marks it again)."""
    try:
        indices = [int(line) for line in path.read_text().split()]
    except (OSError, ValueError) as err:
        raise ValueError(f"weight faces {path}: must be a file of face indices, one per line ({err})") from None
    if indices and (min(indices) < 0 or max(indices) >= faces):
        raise ValueError(f"weight faces {path}: indices must be in 0..{faces - 1}")
    return np.bincount(np.array(indices, dtype=np.int64), minlength=faces)


def _add_scale_argument(parser) -> None:
    parser.add_argument("--scale", type=_number("scale"), default=1.0, metavar="FACTOR",
                        help="multiply the mesh's coordinates by FACTOR first, to make them mm (25.4 for inches; default: 1)")


def _read_input(arguments: argparse.Namespace) -> trimesh.Trimesh:
    """The input mesh, repaired if asked, scaled to mm (``--scale``)."""
    if not (math.isfinite(arguments.scale) and arguments.scale > 0):
        raise ValueError(f"scale = {arguments.scale}: must be a positive number")
    mesh = read_mesh(arguments.mesh, repair=arguments.repair)
    if arguments.scale != 1.0:
        mesh = trimesh.Trimesh(mesh.vertices * arguments.scale, mesh.faces, process=False)
    return mesh


def _add_deform_arguments(parser) -> None:
    parser.add_argument("--pin", type=_numbers(3, "pin"), action="append", help="x,y,z (mm) to hold on the cut plane; repeat")
    parser.add_argument("--suggest-pins", type=_whole_number("suggest_pins"), default=0, metavar="N", help="also pin N suggested medial points (default: 0)")
    parser.add_argument("--weight-faces", type=Path, help="file of face indices to keep stiff, one per line (repeat an index to weigh it more)")
    parser.add_argument("--max-runs", type=_whole_number("max_runs"), default=DeformSettings().max_runs, help=f"budget of elastoplastic runs (default: {DeformSettings().max_runs})")
    parser.add_argument("--smoothing", type=_number("smoothing"), default=DeformSettings().smoothing_strength, help=f"rotation smoothing gamma, 0..1 (default: {DeformSettings().smoothing_strength})")
    parser.add_argument("--deform-tolerance", type=_number("deform_tolerance"), default=DeformSettings().tolerance, help=f"tau of the post-processing (default: {DeformSettings().tolerance})")


def _add_castable_parser(commands) -> None:
    castable = commands.add_parser("castable", help="deform a closed mesh until a two-piece mold can cast it (seed 000)")
    castable.add_argument("mesh", type=Path, help="closed mesh: .obj .stl .ply .off .3mf (mm)")
    castable.add_argument("-o", "--output", type=Path, help="deformed mesh, format by suffix (default: <mesh stem>_castable.obj)")
    castable.add_argument("--plane", type=_numbers(4, "plane"), help="cut plane nx,ny,nz,offset (n.x = offset, mm); default: the optimal plane")
    castable.add_argument("--repair", action="store_true", help="fix orientation and fill small holes first")
    _add_scale_argument(castable)
    _add_deform_arguments(castable)
    castable.set_defaults(handler=_run_castable)


def _add_mold_parser(commands) -> None:
    mold = commands.add_parser("mold", help="two-piece mold box of a castable mesh (STL, 3MF, JSON report)")
    mold.add_argument("mesh", type=Path, help="closed mesh: .obj .stl .ply .off .3mf (mm)")
    mold.add_argument("-o", "--output", type=Path, help="output folder, created if missing (default: <mesh stem>_mold)")
    mold.add_argument("--plane", type=_numbers(4, "plane"), help="cut plane nx,ny,nz,offset (n.x = offset, mm); default: the optimal plane")
    mold.add_argument("--cavities", type=_grid, default=(1, 1), metavar="CxR", help="cavities: C side by side, R stacked along the pour direction (default: 1x1)")
    mold.add_argument("--pour", type=_numbers(3, "pour"), help="pour direction x,y,z (projected on the plane); default: +z, or the longest in-plane axis for a horizontal plane")
    mold.add_argument("--spout", type=_numbers(3, "spout"), help="x,y,z (mm) near which the spout leaves the parting line; default: its highest point")
    mold.add_argument("--proof-step", type=_number("proof_step"), default=0.5, help="step (mm) of the demolding proof by translation (default: 0.5)")
    mold.add_argument("--repair", action="store_true", help="fix orientation and fill small holes before building")
    _add_scale_argument(mold)
    mold.add_argument("--deform", action="store_true", help="first deform the shape until it is castable (as `fabkernel castable`)")
    _add_deform_arguments(mold)
    for name, default, meta in field_info(MoldBox):
        if name in MOLD_GRID_FIELDS:
            continue
        unit = f" [{meta['unit']}]".replace("%", "%%") if meta["unit"] else ""  # argparse formats help with %
        parse = _whole_number(name) if meta["unit"] == "" else _number(name)
        mold.add_argument(_option(name), dest=name, type=parse, default=default, metavar="VALUE",
                          help=f"{meta['description']}{unit} (default: {default})")
    mold.set_defaults(handler=_run_mold)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``fabkernel``."""
    parser = argparse.ArgumentParser(prog="fabkernel", description="Turns shapes into things that can be made.")
    parser.add_argument("--version", action="version", version=f"fabkernel {__version__}")
    commands = parser.add_subparsers(dest="command", required=True)
    joint = commands.add_parser("joint", help="build a print-in-place joint and write it")
    joints = joint.add_subparsers(dest="joint", required=True)
    for command, joint_name in JOINT_COMMANDS.items():
        _add_joint_parser(joints, command, joint_name)
    _add_analyze_parser(commands)
    _add_mold_parser(commands)
    _add_castable_parser(commands)
    add_ribs_parser(commands, _number, _report_progress)
    demo = commands.add_parser("demo", help="write every joint in every format, the sample figurine's mold and the optimized shelf, and print their figures")
    demo.add_argument("-o", "--output", type=Path, default=Path("fabkernel_demo"), help="output folder (default: fabkernel_demo)")
    demo.set_defaults(handler=_run_demo)
    return parser


def _run_joint(arguments: argparse.Namespace) -> int:
    joint_type = JOINT_TYPES[arguments.joint_name]
    values = {name: getattr(arguments, name) for name, _, _ in field_info(joint_type)}
    joint = joint_type(**values)
    check_output_paths(arguments.output)
    result = joint.build()
    for path in arguments.output:
        for written in write_joint(path, arguments.joint_name, joint, result, split_stl=arguments.split):
            print(written)
    return 0


def _run_analyze(arguments: argparse.Namespace) -> int:
    output = arguments.output or Path(f"{arguments.mesh.stem}_analysis.json")
    if not output.parent.is_dir():
        raise ValueError(f"output {output}: folder {output.parent} does not exist")
    mesh = _read_input(arguments)
    result, report = analyze(
        mesh.vertices, mesh.faces, plane=arguments.plane, tolerance=arguments.tolerance,
        directions=arguments.direction, progress=_report_progress, exact=arguments.exact,
    )
    report = {"mesh": str(arguments.mesh), "vertices": len(mesh.vertices), "faces": len(mesh.faces), **report}
    pictures = write_pictures(result.state, report, output.with_suffix(""))
    atomic_write(output, lambda temporary: temporary.write_text(json.dumps(report, indent=2)))
    print(f"energy {report['energy']:.6g}, violating area {100 * report['violating_area_fraction']:.2f} %, "
          f"minimum draft {report['minimum_draft_degrees']:.2f} deg, "
          f"{len(report['castable_directions'])} of {report['directions_tested']} directions castable")
    for path in (*pictures, output):
        print(path)
    return 0


def _run_mold(arguments: argparse.Namespace) -> int:
    values = {name: getattr(arguments, name) for name, _, _ in field_info(MoldBox) if name not in MOLD_GRID_FIELDS}
    box = MoldBox(**values, columns=arguments.cavities[0], rows=arguments.cavities[1])
    output = arguments.output or Path(f"{arguments.mesh.stem}_mold")
    if not output.parent.is_dir():
        raise ValueError(f"output {output}: folder {output.parent} does not exist")
    mesh = _read_input(arguments)
    if arguments.deform:
        job = _deform(arguments, mesh)
        state = job.deformation.state
        if not job.deformation.castable:
            raise ValueError(f"the deformation did not make it castable (energy {job.deformation.energy:.3g} at tau {state.tolerance}"
                             f"{''.join('; ' + limitation for limitation in job.deformation.limitations)}); no mold written; "
                             "`fabkernel castable` writes its best result to look at")
    else:
        state = best_state(mesh.vertices, mesh.faces, arguments.plane, progress=_report_progress).state
    mold = build_mold(state, box, up=arguments.pour, spout_at=arguments.spout, progress=_report_progress)
    traces = mold_demolding(mold, arguments.proof_step)
    locked = [name for name, trace in traces.items() if not trace.clear]
    if locked:
        worst = max(traces[name].largest_interference for name in locked)
        raise GeometryError(f"the demolding proof failed ({', '.join(locked)}: up to {worst:.3g} mm^3 of interference); no mold written")
    report = {"mesh": str(arguments.mesh), "vertices": len(mesh.vertices), "faces": len(mesh.faces), **mold_report(mold, traces)}
    if arguments.deform:
        report["deformation"] = job.report()
    written = write_mold(mold, output, arguments.mesh.stem, report)
    volumes = report["volumes_mm3"]
    print(f"block {' x '.join(f'{size:.1f}' for size in report['block_size_mm'])} mm, halves {volumes['half_1']:.0f} + "
          f"{volumes['half_2']:.0f} mm3, cavities {volumes['cavities']:.0f} mm3, minimum wall {report['minimum_wall_mm']:.2f} mm, "
          f"{len(mold.keys)} keys, {len(mold.slits)} slits, {len(report['vents'])} vents; demolding proof clear")
    for path in written:
        print(path)
    return 0


def _deform(arguments: argparse.Namespace, mesh):
    """The castability deformation the arguments ask for (``castable`` and ``mold --deform``)."""
    settings = DeformSettings(max_runs=arguments.max_runs, smoothing_strength=arguments.smoothing, tolerance=arguments.deform_tolerance)
    marks = None if arguments.weight_faces is None else _read_marks(arguments.weight_faces, len(mesh.faces))
    pins = [list(point) for point in arguments.pin or []]
    if arguments.suggest_pins:
        pins += suggested_pins(mesh.vertices, mesh.faces, count=arguments.suggest_pins).tolist()
    return deform_to_castable(mesh.vertices, mesh.faces, arguments.plane, pins, marks, settings, progress=_report_progress)


def _run_castable(arguments: argparse.Namespace) -> int:
    output = arguments.output or Path(f"{arguments.mesh.stem}_castable.obj")
    if not output.parent.is_dir():
        raise ValueError(f"output {output}: folder {output.parent} does not exist")
    if output.suffix.lower() not in MESH_SUFFIXES:
        raise ValueError(f"output {output}: unknown format {output.suffix!r}; use one of {', '.join(MESH_SUFFIXES)}")
    mesh = _read_input(arguments)
    job = _deform(arguments, mesh)
    state = job.deformation.state
    written = [atomic_write(output, lambda temporary: trimesh.Trimesh(state.vertices, state.faces, process=False).export(temporary))]
    report = {"mesh": str(arguments.mesh), "output": str(output), **job.report()}
    report_path = output.with_name(f"{output.stem}_castable.json")
    written.append(write_displacement_picture(job, output.with_name(f"{output.stem}_displacement.png")))
    written.append(atomic_write(report_path, lambda temporary: temporary.write_text(json.dumps(report, indent=2))))
    verdict = "castable" if job.deformation.castable else "NOT castable (best result written)"
    print(f"{verdict}: energy {job.deformation.energy:.3g} at tau {state.tolerance}, {job.deformation.runs} runs, "
          f"Hausdorff {job.relative_hausdorff:.4f} of the diagonal, volume {100 * job.volume_change:+.2f} %")
    for limitation in job.deformation.limitations:
        print(f"limitation: {limitation}")
    for path in written:
        print(path)
    return 0 if job.deformation.castable else EXIT_FAILURE


def _report_progress(done: int, total: int, message: str) -> None:
    width = 20
    filled = width * done // max(total, 1)
    print(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} {message:<24}", end="", file=sys.stderr, flush=True)
    if done == total:
        print(file=sys.stderr)


def _run_demo(arguments: argparse.Namespace) -> int:
    rows = run_demo(arguments.output, progress=_report_progress)
    mold = run_mold_demo(arguments.output, progress=_report_progress)
    ribs = run_ribs_demo(arguments.output, progress=_report_progress)
    print(f"wrote {sum(len(row.files) for row in rows) + len(mold.files) + len(ribs.files)} files to {arguments.output}")
    print(format_table(rows))
    print()
    print(format_mold(mold))
    print()
    print(format_ribs(ribs))
    return 0 if mold.demolding_clear and ribs.largest_stress_ratio <= 1 + 1e-6 else EXIT_FAILURE


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status."""
    parser = build_parser()
    arguments = parser.parse_args(argv)
    try:
        return arguments.handler(arguments)
    except ValueError as err:  # ParameterError and unknown output formats
        print(f"fabkernel: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    except (GeometryError, OpenScadError, OSError) as err:  # ExportError is an OSError
        print(f"fabkernel: failed: {err}", file=sys.stderr)
        return EXIT_FAILURE
