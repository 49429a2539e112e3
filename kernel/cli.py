"""The ``fabkernel`` command line (also ``python -m kernel``).

    fabkernel joint hinge --radius 5 --length 40 --clearance 0.3 \\
        --min-angle -90 --max-angle 90 -o hinge.step -o hinge.stl
    fabkernel analyze part.obj --plane 0,0,1,0 -o part_analysis.json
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

from kernel import __version__
from kernel.booleans import GeometryError
from kernel.cast_analysis import analyze, write_pictures
from kernel.export import atomic_write
from kernel.demo import format_table, run_demo
from kernel.joint_output import OUTPUT_SUFFIXES, check_output_paths, write_joint
from kernel.joints import JOINT_TYPES
from kernel.mesh_io import read_mesh
from kernel.parameters import field_info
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
    analyze.add_argument("--repair", action="store_true", help="fix orientation and fill small holes before analysing")
    analyze.set_defaults(handler=_run_analyze)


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
    demo = commands.add_parser("demo", help="write every joint in every format and print their figures")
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
    mesh = read_mesh(arguments.mesh, repair=arguments.repair)
    result, report = analyze(
        mesh.vertices, mesh.faces, plane=arguments.plane, tolerance=arguments.tolerance,
        directions=arguments.direction, progress=_report_progress,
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


def _report_progress(done: int, total: int, message: str) -> None:
    width = 20
    filled = width * done // max(total, 1)
    print(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} {message:<24}", end="", file=sys.stderr, flush=True)
    if done == total:
        print(file=sys.stderr)


def _run_demo(arguments: argparse.Namespace) -> int:
    rows = run_demo(arguments.output, progress=_report_progress)
    print(f"wrote {sum(len(row.files) for row in rows)} files to {arguments.output}")
    print(format_table(rows))
    return 0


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
