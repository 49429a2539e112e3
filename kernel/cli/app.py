"""The ``fabkernel`` command line (also ``python -m kernel``).

    fabkernel joint hinge --radius 5 --length 40 --clearance 0.3 \\
        --min-angle -90 --max-angle 90 -o hinge.step -o hinge.stl
    fabkernel analyze part.obj --plane 0,0,1,0 -o part_analysis.json
    fabkernel mold part.obj -o part_mold --wall 8 --keys 4 --cavities 2x2
    fabkernel castable part.obj -o part_castable.obj --pin 0,0,10
    fabkernel mold part_castable.obj --state part_castable_castable.json
    fabkernel mold part.obj --deform -o part_mold
    fabkernel ribs shelf.stl --support plane:0,0,0,1,0,0,0.01 --support plane:80,0,0,1,0,0,0.01 \\
        --load area:0.0066,0,0,-1 --max-thickness 4 --cell-size 8 -o shelf_ribs.step -o shelf_ribs.stl
    fabkernel demo -o demo_out

Every rule (parameters, input files, output files: see
:mod:`kernel.cli.paths`) is checked before any work: a broken one prints the
rule and exits with status 2, nothing written. Kernel or export failures and
running out of memory exit with 1, Ctrl-C with 130, never with a traceback
and never leaving a partial file. ``--force`` replaces existing outputs,
``--quiet`` prints only errors, ``--json`` prints the report to stdout
(:mod:`kernel.cli.progress`).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import trimesh

from kernel import __version__
from kernel.core.errors import GeometryError
from kernel.casting.analysis.report import analyze, write_pictures
from kernel.casting.analysis.castability import CastState, snap_to_plane
from kernel.casting.analysis.search import best_state
from kernel.casting.deformation.job import deform_to_castable, write_displacement_picture
from kernel.cli.pour_box import add_pour_box_parser
from kernel.cli.ribs import add_ribs_parser
from kernel.casting.deformation.deform import DeformSettings
from kernel.cli.paths import check_inputs, check_outputs, referenced_files
from kernel.cli.command import EXIT_INTERRUPTED
from kernel.core.optional import require_extra
from kernel.cli.progress import Reporter
from kernel.cli.demo import demo_files, format_mold, format_ribs, format_table, run_demo, run_mold_demo, run_ribs_demo
from kernel.casting.mold.demolding import mold_demolding
from kernel.brep.export import all_or_none, atomic_write
from kernel.print_in_place.output import OUTPUT_SUFFIXES, check_output_paths, joint_files, write_joint
from kernel.print_in_place.joint_solids import JOINT_TYPES
from kernel.core.limits import UNIT_SCALES, scale_advice, size_text, unit_warning
from kernel.mesh.io import MESH_SUFFIXES, read_mesh
from kernel.casting.mold.box import MoldBox, build_mold
from kernel.casting.mold.output import mold_files, mold_report, write_mold
from kernel.core.parameters import field_info
from kernel.casting.deformation.pins import suggested_pins
from kernel.print_in_place.openscad import OpenScadError

EXIT_USAGE = 2
EXIT_FAILURE = 1

REPORT_SUFFIX = ".json"
"""The suffix of every JSON report (``analyze -o``)."""

JOINT_COMMANDS = {"hinge": "hinge", "ball-socket": "ball_socket", "slider": "slider"}
"""Command-line joint names and the joint names of :data:`kernel.print_in_place.joint_solids.JOINT_TYPES`."""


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


def _common_options() -> argparse.ArgumentParser:
    """The options every command takes (a parent parser)."""
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--force", action="store_true", help="replace output files that exist (never an input)")
    common.add_argument("--quiet", action="store_true", help="print nothing but errors")
    common.add_argument("--json", action="store_true",
                        help="print the report as JSON to stdout, the only thing printed there (progress stays on stderr)")
    return common


def _add_joint_parser(subparsers, command: str, joint_name: str, common: argparse.ArgumentParser) -> None:
    joint_type = JOINT_TYPES[joint_name]
    summary = (joint_type.__doc__ or "").strip().splitlines()[0]
    parser = subparsers.add_parser(command, help=summary, description=summary, parents=[common])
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


def _add_analyze_parser(commands, common: argparse.ArgumentParser) -> None:
    analyze = commands.add_parser("analyze", help="castability of a mesh for a two-piece mold (JSON report)", parents=[common])
    analyze.add_argument("mesh", type=Path, help="closed mesh: .obj .stl .ply .off .3mf (mm)")
    analyze.add_argument("-o", "--output", type=Path, help="report file, .json; the pictures <stem>_removability.png and "
                         "<stem>_gauss_sphere.png go beside it (default: <mesh stem>_analysis.json here)")
    analyze.add_argument("--plane", type=_numbers(4, "plane"), help="cut plane nx,ny,nz,offset (n.x = offset, mm); default: the optimal plane")
    analyze.add_argument("--direction", type=_numbers(3, "direction"), action="append", help="x,y,z to test for castability; repeat; default: principal axes, the largest faces' normals and 64 sampled directions")
    analyze.add_argument("--tolerance", type=_number("tolerance"), default=0.0, help="tau of the removability condition N.d >= tau (default: 0)")
    analyze.add_argument("--exact", action="store_true", help="test the exact candidate directions of seed 002 §4.2 (parts up to 5,000 faces)")
    _add_repair_arguments(analyze)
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
    except OSError as err:
        raise ValueError(f"weight faces {path}: can't be read ({err.strerror}); it must be a file of face indices, one per line") from None
    except (ValueError, UnicodeDecodeError) as err:
        bad = str(err).split(": ")[-1] if isinstance(err, ValueError) else "binary data"
        raise ValueError(f"weight faces {path}: {bad} is not a whole number; it must be a file of face indices, one per line") from None
    if indices and (min(indices) < 0 or max(indices) >= faces):
        raise ValueError(f"weight faces {path}: indices must be in 0..{faces - 1}")
    return np.bincount(np.array(indices, dtype=np.int64), minlength=faces)


UNITS = {"mm": 1.0, **{unit: UNIT_SCALES[unit] for unit in ("cm", "m", "in")}}
"""``--units``: mm per unit of the mesh file."""


def _add_repair_arguments(parser) -> None:
    parser.add_argument("--repair", action="store_true",
                        help="merge cracks, fix orientation and fill holes up to --max-hole first (each change is reported)")
    parser.add_argument("--max-hole", type=_number("max_hole"), metavar="MM",
                        help="longest hole boundary --repair fills, mm (default: 25 %% of the part's diagonal)")


def _add_scale_argument(parser) -> None:
    parser.add_argument("--scale", type=_number("scale"), default=1.0, metavar="FACTOR",
                        help="multiply the mesh's coordinates by FACTOR first, to make them mm (25.4 for inches; default: 1)")
    parser.add_argument("--units", choices=sorted(UNITS), help="the unit of the mesh file (sets --scale: cm 10, m 1000, in 25.4)")


def _mesh_scale(arguments: argparse.Namespace) -> float:
    """mm per mesh unit from ``--scale`` or ``--units`` (not both); ValueError otherwise."""
    scale = arguments.scale
    if not (math.isfinite(scale) and scale > 0):
        raise ValueError(f"scale = {scale}: must be a positive number")
    if arguments.units is None:
        return scale
    if scale != 1.0:
        raise ValueError(f"scale = {scale:g}: give either --scale or --units (--units {arguments.units} is --scale "
                         f"{UNITS[arguments.units]:g}), not both")
    return UNITS[arguments.units]


def _read_input(arguments: argparse.Namespace) -> trimesh.Trimesh:
    """The input mesh, repaired if asked, scaled to mm (``--scale``), and checked
    before any kernel stage: the deformation's settings and face count, the part's
    size and a mold's face count (:mod:`kernel.core.limits`), and crossing faces."""
    from kernel.core.limits import check_castable_faces, check_mold_faces, check_part_size, part_size
    from kernel.mesh.io import check_self_intersections
    from kernel.casting.deformation.pins import check_suggestion_count

    scale = _mesh_scale(arguments)
    if getattr(arguments, "suggest_pins", 0):
        check_suggestion_count(arguments.suggest_pins, "suggest_pins")
    if _deforms(arguments):
        _deform_settings(arguments)
    mesh = read_mesh(arguments.mesh, repair=arguments.repair, repair_option="--repair",
                     max_hole=arguments.max_hole, max_hole_option="--max-hole")
    file_size = part_size(mesh.vertices)  # in the file's own units: the factors suggested are for it
    if scale != 1.0:
        mesh = trimesh.Trimesh(mesh.vertices * scale, mesh.faces, process=False, metadata=mesh.metadata)
    check_part_size(mesh.vertices, "scale", scale, scale_advice(file_size))
    warning = unit_warning(part_size(mesh.vertices), file_size)
    if warning:
        arguments.reporter.say(f"warning: {warning}")
    if _deforms(arguments):
        check_castable_faces(len(mesh.faces))
    if arguments.command == "mold":
        columns, rows = arguments.cavities
        check_mold_faces(len(mesh.faces), columns * rows)
    mesh = check_self_intersections(mesh, arguments.mesh.name, arguments.repair, "--repair")
    for change in mesh.metadata.get("repairs", []):
        arguments.reporter.say(f"repair: {change}")
    return mesh


def _add_deform_arguments(parser) -> None:
    parser.add_argument("--pin", type=_numbers(3, "pin"), action="append", help="x,y,z (mm) to hold on the cut plane; repeat")
    parser.add_argument("--suggest-pins", type=_whole_number("suggest_pins"), default=0, metavar="N", help="also pin N suggested medial points (default: 0)")
    parser.add_argument("--weight-faces", type=Path, help="file of face indices to keep stiff, one per line (repeat an index to weigh it more)")
    parser.add_argument("--max-runs", type=_whole_number("max_runs"), default=DeformSettings().max_runs, help=f"budget of elastoplastic runs (default: {DeformSettings().max_runs})")
    parser.add_argument("--smoothing", type=_number("smoothing"), default=DeformSettings().smoothing_strength, help=f"rotation smoothing gamma, 0..1 (default: {DeformSettings().smoothing_strength})")
    parser.add_argument("--deform-tolerance", type=_number("deform_tolerance"), default=DeformSettings().tolerance, help=f"tau of the post-processing (default: {DeformSettings().tolerance})")
    parser.add_argument("--seed", type=_whole_number("seed"), default=0, help="seed of the plane search and the suggested pins: the same seed, the same plane (default: 0)")


def _add_castable_parser(commands, common: argparse.ArgumentParser) -> None:
    castable = commands.add_parser("castable", help="deform a closed mesh until a two-piece mold can cast it (seed 000)",
                                   parents=[common])
    castable.add_argument("mesh", type=Path, help="closed mesh: .obj .stl .ply .off .3mf (mm)")
    castable.add_argument("-o", "--output", type=Path, help="deformed mesh, format by suffix (default: <mesh stem>_castable.obj)")
    castable.add_argument("--plane", type=_numbers(4, "plane"), help="cut plane nx,ny,nz,offset (n.x = offset, mm); default: the optimal plane")
    _add_repair_arguments(castable)
    _add_scale_argument(castable)
    _add_deform_arguments(castable)
    castable.set_defaults(handler=_run_castable)


def _add_mold_parser(commands, common: argparse.ArgumentParser) -> None:
    mold = commands.add_parser("mold", help="two-piece mold box of a castable mesh (STL, 3MF, JSON report)", parents=[common])
    mold.add_argument("mesh", type=Path, help="closed mesh: .obj .stl .ply .off .3mf (mm)")
    mold.add_argument("-o", "--output", type=Path, help="output folder, created if missing (default: <mesh stem>_mold)")
    mold.add_argument("--plane", type=_numbers(4, "plane"), help="cut plane nx,ny,nz,offset (n.x = offset, mm); default: the optimal plane")
    mold.add_argument("--state", type=Path, metavar="REPORT",
                      help="the JSON report of `fabkernel castable` (<stem>_castable.json): its plane, removal directions and tolerance")
    mold.add_argument("--cavities", type=_grid, default=(1, 1), metavar="CxR", help="cavities: C side by side, R stacked along the pour direction (default: 1x1)")
    mold.add_argument("--pour", type=_numbers(3, "pour"), help="pour direction x,y,z (projected on the plane); default: +z, or the longest in-plane axis for a horizontal plane")
    mold.add_argument("--spout", type=_numbers(3, "spout"), help="x,y,z (mm) near which the spout leaves the parting line; default: its highest point")
    _add_repair_arguments(mold)
    _add_scale_argument(mold)
    mold.add_argument("--deform", action="store_true", help="first deform the shape until it is castable (as `fabkernel castable`); "
                      "the deformed cast goes into the output folder as <mesh stem>_castable.obj")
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
    common = _common_options()
    commands = parser.add_subparsers(dest="command", required=True)
    joint = commands.add_parser("joint", help="build a print-in-place joint and write it")
    joints = joint.add_subparsers(dest="joint", required=True)
    for command, joint_name in JOINT_COMMANDS.items():
        _add_joint_parser(joints, command, joint_name, common)
    _add_analyze_parser(commands, common)
    _add_mold_parser(commands, common)
    _add_castable_parser(commands, common)
    add_ribs_parser(commands, _number, common)
    add_pour_box_parser(commands, _number, common)
    demo = commands.add_parser("demo", help="write every joint in every format, the sample figurine's mold and the optimized shelf, "
                               "and print their figures", parents=[common])
    demo.add_argument("-o", "--output", type=Path, default=Path("fabkernel_demo"), help="output folder (default: fabkernel_demo)")
    demo.set_defaults(handler=_run_demo)
    return parser


def _run_joint(arguments: argparse.Namespace) -> int:
    joint_type = JOINT_TYPES[arguments.joint_name]
    values = {name: getattr(arguments, name) for name, _, _ in field_info(joint_type)}
    joint = joint_type(**values)
    check_output_paths(arguments.output, arguments.split)
    _check_files(arguments, [file for path in arguments.output for file in joint_files(path, arguments.split)])
    reporter = arguments.reporter
    reporter.progress(0, 2, f"building the {arguments.joint}")
    result = joint.build()
    reporter.progress(1, 2, "writing")
    with all_or_none() as written:
        for path in arguments.output:
            write_joint(path, arguments.joint_name, joint, result, split_stl=arguments.split)
    reporter.progress(2, 2, "done")
    for path in written:
        reporter.say(str(path))
    reporter.result(_joint_report(arguments.joint_name, joint, result, written))
    return 0


def _joint_report(joint_name: str, joint, result, written: list[Path]) -> dict:
    """What ``joint --json`` prints: the joint, its parameters, body volumes, motion and the files written."""
    motion = result.motion
    return {"joint": joint_name, "parameters": {name: getattr(joint, name) for name, _, _ in field_info(type(joint))},
            "volumes_mm3": {name: float(body.volume) for name, body in result.bodies().items()},
            "motion": {"kind": motion.kind.value, "lower": motion.lower, "upper": motion.upper, "unit": motion.unit},
            "files": [str(path) for path in written]}


def _check_files(arguments: argparse.Namespace, outputs: list[Path], folders: list[Path] = ()) -> None:
    """The inputs exist and the outputs may be written (:mod:`kernel.cli.paths`); ValueError otherwise."""
    inputs = referenced_files(arguments) + ([arguments.state] if getattr(arguments, "state", None) else [])
    check_inputs(inputs)
    check_outputs(outputs, inputs, arguments.force, folders)


def analysis_files(report: Path) -> list[Path]:
    """The files ``analyze`` writes: the pictures of :func:`kernel.casting.analysis.report.write_pictures`, then the report."""
    stem = report.with_suffix("")
    return [stem.with_name(f"{stem.name}_{name}.png") for name in ("removability", "gauss_sphere")] + [report]


def _run_analyze(arguments: argparse.Namespace) -> int:
    output = arguments.output or Path(f"{arguments.mesh.stem}_analysis.json")
    files = analysis_files(output)
    _check_files(arguments, files)
    if output.suffix.lower() != REPORT_SUFFIX:
        raise ValueError(f"output {str(output)!r}: the report is JSON, so its name must end in {REPORT_SUFFIX}; "
                         f"e.g. -o {output.with_suffix(REPORT_SUFFIX).name}")
    mesh = _read_input(arguments)
    reporter = arguments.reporter
    result, report = analyze(
        mesh.vertices, mesh.faces, plane=arguments.plane, tolerance=arguments.tolerance,
        directions=arguments.direction, progress=reporter.progress, exact=arguments.exact,
    )
    report = {"mesh": str(arguments.mesh), "vertices": len(mesh.vertices), "faces": len(mesh.faces), **report}
    reporter.progress(0, 1, "writing")
    with all_or_none() as written:
        write_pictures(result.state, report, output.with_suffix(""))
        atomic_write(output, lambda temporary: temporary.write_text(json.dumps(report, indent=2)))
    reporter.say(f"energy {report['energy']:.6g}, violating area {100 * report['violating_area_fraction']:.2f} %, "
                 f"minimum draft {report['minimum_draft_degrees']:.2f} deg, "
                 f"{len(report['castable_directions'])} of {report['directions_tested']} directions castable")
    for path in written:
        reporter.say(str(path))
    reporter.result(report)
    return 0


CASTABLE_REPORT_KEYS = ("castable", "plane", "direction_1", "direction_2", "tolerance", "castability_energy_by_run")
"""What makes a JSON file a report of ``fabkernel castable`` (``mold --state``)."""


def _castable_report(path: Path) -> dict:
    """The plane, directions and tolerance of a ``castable`` report; ValueError unless it is one."""
    try:
        report = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ValueError(f"state {str(path)!r}: can't be read as JSON ({err}); give the <stem>_castable.json "
                         "that `fabkernel castable` wrote") from None
    missing = [key for key in CASTABLE_REPORT_KEYS if not isinstance(report, dict) or key not in report]
    if missing:
        raise ValueError(f"state {str(path)!r}: not a report of `fabkernel castable` (no {', '.join(missing)}); "
                         "give the <stem>_castable.json it wrote, or the plane with --plane")
    try:
        plane = report["plane"]
        return {"normal": [float(value) for value in plane["normal"]], "offset": float(plane["offset"]),
                "direction_1": [float(value) for value in report["direction_1"]],
                "direction_2": [float(value) for value in report["direction_2"]], "tolerance": float(report["tolerance"])}
    except (TypeError, KeyError, ValueError) as err:
        raise ValueError(f"state {str(path)!r}: its plane or directions are malformed ({err}); "
                         "give the <stem>_castable.json that `fabkernel castable` wrote") from None


@contextmanager
def _sizes_named(vertices):
    """A block whose refusals (ValueError) end by saying the part's size (:func:`kernel.core.limits.size_text`):
    whether keys or a wall fit depends on it, and a wrong unit shows there."""
    try:
        yield
    except ValueError as error:
        if "the part is" in str(error):
            raise
        raise ValueError(f"{error} ({size_text(vertices)})") from None


def _given_state(arguments: argparse.Namespace, mesh) -> CastState:
    """The state of ``--state`` (the castable report's plane, directions, tolerance) with
    the vertices near its plane snapped onto it (:func:`kernel.casting.analysis.castability.snap_to_plane`)."""
    given = _castable_report(arguments.state)
    vertices, moved = snap_to_plane(mesh.vertices, given["normal"], given["offset"])
    if moved:
        arguments.reporter.say(f"snapped {moved} vertices within rounding of the plane onto it")
    return CastState(vertices, mesh.faces, given["normal"], given["offset"], given["direction_1"], given["direction_2"], given["tolerance"])


def _searched_state(arguments: argparse.Namespace, mesh) -> CastState:
    """The optimal directions for ``--plane`` (its near vertices snapped onto it), or the optimal plane."""
    vertices = mesh.vertices
    if arguments.plane is not None:
        vertices, moved = snap_to_plane(vertices, arguments.plane[:3], arguments.plane[3])
        if moved:
            arguments.reporter.say(f"snapped {moved} vertices within rounding of the plane onto it")
    arguments.reporter.progress(0, 1, "finding the cut plane")
    return best_state(vertices, mesh.faces, arguments.plane, progress=arguments.reporter.progress, seed=arguments.seed).state


def _check_mold_options(arguments: argparse.Namespace) -> None:
    """``--state`` goes with neither ``--plane`` nor ``--deform``; ValueError otherwise."""
    if arguments.state is not None and (arguments.plane is not None or arguments.deform):
        other = "--plane" if arguments.plane is not None else "--deform"
        raise ValueError(f"state {str(arguments.state)!r}: --state gives the plane and directions, so it can't go with {other}; "
                         "drop one of them")


def deformed_cast_file(output: Path, stem: str) -> Path:
    """The deformed cast ``mold --deform`` writes beside the mold: ``<output>/<stem>_castable.obj``."""
    return Path(output) / f"{stem}_castable.obj"


def _run_mold(arguments: argparse.Namespace) -> int:
    values = {name: getattr(arguments, name) for name, _, _ in field_info(MoldBox) if name not in MOLD_GRID_FIELDS}
    box = MoldBox(**values, columns=arguments.cavities[0], rows=arguments.cavities[1])
    _check_mold_options(arguments)
    output = arguments.output or Path(f"{arguments.mesh.stem}_mold")
    if arguments.deform:
        require_extra("deform")
    cast_file = deformed_cast_file(output, arguments.mesh.stem)
    _check_files(arguments, mold_files(output, arguments.mesh.stem) + ([cast_file] if arguments.deform else []), folders=[output])
    if arguments.state is not None:
        _castable_report(arguments.state)  # a wrong file is refused before any work
    mesh = _read_input(arguments)
    reporter = arguments.reporter
    with _sizes_named(mesh.vertices):
        if arguments.deform:
            job = _deform(arguments, mesh)
            state = job.deformation.state
            if not job.deformation.castable:
                raise ValueError(f"the deformation did not make it castable (energy {job.deformation.energy:.3g} at tau {state.tolerance}"
                                 f"{''.join('; ' + limitation for limitation in job.deformation.limitations)}); no mold written; "
                                 "`fabkernel castable` writes its best result to look at")
        else:
            state = _given_state(arguments, mesh) if arguments.state is not None else _searched_state(arguments, mesh)
        mold = build_mold(state, box, up=arguments.pour, spout_at=arguments.spout, progress=reporter.progress)
    reporter.progress(0, 1, "demolding proof")
    traces = mold_demolding(mold)  # the continuous proof (kernel.casting.mold.demolding): no step to choose
    locked = [name for name, trace in traces.items() if not trace.clear]
    if locked:
        worst = max(traces[name].largest_interference for name in locked)
        raise GeometryError(f"the demolding proof failed ({', '.join(locked)}: up to {worst:.3g} mm^3 of interference); no mold written")
    report = {"mesh": str(arguments.mesh), "vertices": len(mesh.vertices), "faces": len(mesh.faces), **mold_report(mold, traces)}
    if arguments.deform:
        report["deformation"] = {**job.report(), "cast": str(cast_file)}
    reporter.progress(0, 1, "writing")
    with all_or_none([output]) as written:
        write_mold(mold, output, arguments.mesh.stem, report)
        if arguments.deform:
            _write_cast(cast_file, state)
    volumes = report["volumes_mm3"]
    reporter.say(f"block {' x '.join(f'{size:.1f}' for size in report['block_size_mm'])} mm, halves {volumes['half_1']:.0f} + "
                 f"{volumes['half_2']:.0f} mm3, cavities {volumes['cavities']:.0f} mm3, minimum wall {report['minimum_wall_mm']:.2f} mm, "
                 f"{len(mold.keys)} keys, {len(mold.slits)} slits, {len(report['vents'])} vents, every cavity reached by a channel; "
                 "demolding proof clear")
    for note in mold.vent_notes:
        reporter.say(f"vents: {note}")
    for path in written:
        reporter.say(str(path))
    reporter.result(report)
    return 0


def _deform_settings(arguments: argparse.Namespace) -> DeformSettings:
    """The deformation's settings from ``--max-runs``, ``--smoothing`` and ``--deform-tolerance`` (checked)."""
    return DeformSettings(max_runs=arguments.max_runs, smoothing_strength=arguments.smoothing, tolerance=arguments.deform_tolerance)


def _deforms(arguments: argparse.Namespace) -> bool:
    """Whether the command deforms its input: ``castable``, or ``mold --deform``."""
    return arguments.command == "castable" or getattr(arguments, "deform", False)


def _deform(arguments: argparse.Namespace, mesh):
    """The castability deformation the arguments ask for (``castable`` and ``mold --deform``)."""
    settings = _deform_settings(arguments)
    marks = None if arguments.weight_faces is None else _read_marks(arguments.weight_faces, len(mesh.faces))
    pins = [list(point) for point in arguments.pin or []]
    if arguments.suggest_pins:
        pins += suggested_pins(mesh.vertices, mesh.faces, count=arguments.suggest_pins, seed=arguments.seed).tolist()
    return deform_to_castable(mesh.vertices, mesh.faces, arguments.plane, pins, marks, settings,
                              progress=arguments.reporter.progress, seed=arguments.seed)


FULL_PRECISION_DIGITS = 17
"""Decimals of the coordinates of a cast written as text (OBJ, OFF): every float64
coordinate then reads back within 1e-17 mm, so the parting line stays on the plane.
trimesh's default of 8 decimals left it up to 5e-9 mm off a tilted plane, and the
mold's halves then came out with slivers that single precision could not keep."""

SINGLE_PRECISION_SUFFIXES = (".stl", ".ply", ".3mf")
"""Formats that store coordinates as float32 (trimesh writes PLY in float32 too)."""


def _single_precision_cast(state: CastState) -> tuple[trimesh.Trimesh, list[str]]:
    """The cast as a single-precision file keeps it (:func:`kernel.mesh.io.single_precision_mesh`,
    repaired before writing) and what rounding broke: closedness and manifoldness and,
    for a castable state, castability (after snapping onto the plane, as ``mold`` does
    when it reads the file)."""
    from kernel.casting.analysis.castability import is_castable
    from kernel.mesh.io import single_precision_mesh

    rounded, problems = single_precision_mesh(state.vertices, state.faces)
    if problems or not is_castable(state.with_(tolerance=0.0)):
        return rounded, problems
    snapped, _ = snap_to_plane(rounded.vertices, state.plane_normal, state.plane_offset)
    if not is_castable(state.with_(vertices=snapped, faces=rounded.faces, tolerance=0.0)):
        return rounded, ["no longer castable: rounding turned faces against their removal direction"]
    return rounded, []


def _write_cast(path: Path, state: CastState) -> Path:
    """Write the cast of ``state`` to ``path`` (format by suffix): text formats at
    :data:`FULL_PRECISION_DIGITS`, single-precision ones as they will be read back, and
    only if that keeps the cast closed, manifold and castable (GeometryError before
    anything is written otherwise)."""
    kind = path.suffix.lower()[1:]
    if path.suffix.lower() in SINGLE_PRECISION_SUFFIXES:
        rounded, problems = _single_precision_cast(state)
        if problems:
            raise GeometryError(f"output {path}: the cast does not survive the single precision of {path.suffix} "
                                f"({'; '.join(problems)}); write it as .obj or .off (full precision)")
        return atomic_write(path, lambda temporary: rounded.export(temporary, file_type=kind))
    mesh = trimesh.Trimesh(state.vertices, state.faces, process=False)
    return atomic_write(path, lambda temporary: mesh.export(temporary, file_type=kind, digits=FULL_PRECISION_DIGITS))


def castable_files(output: Path) -> list[Path]:
    """The files ``castable`` writes: the deformed mesh, its displacement picture and its report."""
    return [output, output.with_name(f"{output.stem}_displacement.png"), output.with_name(f"{output.stem}_castable.json")]


def _run_castable(arguments: argparse.Namespace) -> int:
    output = arguments.output or Path(f"{arguments.mesh.stem}_castable.obj")
    require_extra("deform")
    _check_files(arguments, castable_files(output))
    if output.suffix.lower() not in MESH_SUFFIXES:
        raise ValueError(f"output {output}: unknown format {output.suffix!r}; use one of {', '.join(MESH_SUFFIXES)}")
    mesh = _read_input(arguments)
    job = _deform(arguments, mesh)
    state = job.deformation.state
    report = {"mesh": str(arguments.mesh), "output": str(output), **job.report()}
    reporter = arguments.reporter
    reporter.progress(0, 1, "writing")
    with all_or_none() as written:
        _write_cast(output, state)
        write_displacement_picture(job, castable_files(output)[1])
        atomic_write(castable_files(output)[2], lambda temporary: temporary.write_text(json.dumps(report, indent=2)))
    verdict = "castable" if job.deformation.castable else "NOT castable (best result written)"
    reporter.say(f"{verdict}: energy {job.deformation.energy:.3g} at tau {state.tolerance}, {job.deformation.runs} runs, "
                 f"Hausdorff {job.relative_hausdorff:.4f} of the diagonal, volume {100 * job.volume_change:+.2f} %")
    for limitation in job.deformation.limitations:
        reporter.say(f"limitation: {limitation}")
    for path in written:
        reporter.say(str(path))
    reporter.result(report)
    return 0 if job.deformation.castable else EXIT_FAILURE


def _run_demo(arguments: argparse.Namespace) -> int:
    require_extra("ribs")  # the demo's last part, the optimized shelf
    _check_files(arguments, demo_files(arguments.output), folders=[arguments.output])
    reporter = arguments.reporter
    with all_or_none([arguments.output]) as written:
        rows = run_demo(arguments.output, progress=reporter.progress)
        mold = run_mold_demo(arguments.output, progress=reporter.progress)
        ribs = run_ribs_demo(arguments.output, progress=reporter.progress)
    reporter.say(f"wrote {len(written)} files to {arguments.output}")
    reporter.say(format_table(rows))
    reporter.say("")
    reporter.say(format_mold(mold))
    reporter.say("")
    reporter.say(format_ribs(ribs))
    reporter.result({"joints": [_plain(row) for row in rows], "mold": _plain(mold), "ribs": _plain(ribs),
                     "files": [str(path) for path in written]})
    return 0 if mold.demolding_clear and ribs.largest_stress_ratio <= 1 + 1e-6 else EXIT_FAILURE


def _plain(figures) -> dict:
    """A demo dataclass as JSON-ready values (paths as strings, the motion as a dict)."""
    plain = {}
    for name in figures.__dataclass_fields__:
        value = getattr(figures, name)
        if name == "files":
            value = [str(path) for path in value]
        elif name == "motion":
            value = {"kind": value.kind.value, "lower": value.lower, "upper": value.upper, "unit": value.unit}
        elif isinstance(value, tuple):
            value = list(value)
        plain[name] = value
    return plain


def value_options(parser: argparse.ArgumentParser) -> tuple[set[str], set[str]]:
    """(long options that take a value, every long option) of ``parser`` and its sub-commands."""
    takes_value, every = set(), set()
    for action in parser._actions:  # argparse has no public walk of its options
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                more_values, more = value_options(sub)
                takes_value |= more_values
                every |= more
            continue
        names = {name for name in action.option_strings if name.startswith("--")}
        every |= names
        if action.nargs != 0:
            takes_value |= names
    return takes_value, every


def _looks_like_number(text: str) -> bool:
    """Whether ``text`` is a negative number (or numbers, comma-separated) rather than an option: -1e2, -inf, -.5, -1,0,0."""
    first = text[1:].split(",")[0].lower()
    return text.startswith("-") and (first[:1].isdigit() or first[:1] == "." or first in ("inf", "infinity", "nan"))


def joined_values(parser: argparse.ArgumentParser, argv: Sequence[str]) -> list[str]:
    """``argv`` with ``--option -1e2`` written ``--option=-1e2`` wherever the option takes a value.

    argparse reads only ``-5`` and ``-.5`` as negative numbers, so ``--radius -inf``,
    ``--min-angle -1e2`` or ``--pin -5,0,0`` would come out as a missing value
    instead of reaching the rule that judges the number.
    """
    takes_value, every = value_options(parser)
    joined, index = [], 0
    while index < len(argv):
        token = argv[index]
        if token == "--":
            joined += argv[index:]
            break
        candidates = {token} if token in every else {name for name in every if name.startswith(token)}
        if (token.startswith("--") and "=" not in token and candidates and candidates <= takes_value
                and index + 1 < len(argv) and _looks_like_number(argv[index + 1])):
            joined.append(f"{token}={argv[index + 1]}")
            index += 2
            continue
        joined.append(token)
        index += 1
    return joined


MEMORY_ADVICE = ("ran out of memory; try a smaller input (fewer faces: decimate the mesh; check --scale) "
                 "or coarser settings (a larger --cell-size, fewer cavities)")
"""What ``fabkernel`` says when the work needs more memory than there is."""


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status (0 done, 1 failed, 2 refused, 130 interrupted)."""
    reporter = Reporter()
    try:
        parser = build_parser()
        arguments = parser.parse_args(joined_values(parser, sys.argv[1:] if argv is None else list(argv)))
        reporter = arguments.reporter = Reporter(quiet=arguments.quiet, json_output=arguments.json)
        return arguments.handler(arguments)
    except KeyboardInterrupt:
        reporter.error("interrupted", "")
        return EXIT_INTERRUPTED
    except MemoryError:
        reporter.error("failed", MEMORY_ADVICE)
        return EXIT_FAILURE
    except ValueError as err:  # ParameterError, MeshError and the file rules
        reporter.error("error", str(err))
        return EXIT_USAGE
    except ImportError as err:  # a missing extra (kernel.core.optional.MissingExtraError) names itself and its pip line
        reporter.error("failed", str(err))
        return EXIT_FAILURE
    except (GeometryError, OpenScadError, OSError) as err:  # ExportError is an OSError
        reporter.error("failed", str(err))
        return EXIT_FAILURE
    except Exception as err:  # a kernel library (numpy, OCP, manifold) failed in a way not translated yet
        text = " ".join(str(err).split())  # one line, whatever the library put in its message
        reporter.error("failed", f"{type(err).__name__}: {text}" if text else type(err).__name__)
        return EXIT_FAILURE
