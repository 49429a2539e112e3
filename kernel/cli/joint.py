"""``fabkernel joint hinge|ball-socket|slider``: build a print-in-place joint and write it.

    fabkernel joint hinge --radius 5 --length 40 --clearance 0.3 \\
        --min-angle -90 --max-angle 90 -o hinge.step -o hinge.stl

One option per field of the joint's parameter dataclass
(:mod:`kernel.print_in_place.parameters`, light), so the parser knows every
parameter, unit and default without build123d; the handler imports the
joints' façade (:mod:`kernel.joints`) when it runs.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from kernel.cli.command import held_interrupts
from kernel.cli.inputs import check_files
from kernel.cli.options import number, option
from kernel.core.files import all_or_none
from kernel.core.parameters import field_info
from kernel.print_in_place.output import OUTPUT_SUFFIXES, check_output_paths, joint_files
from kernel.print_in_place.parameters import JOINT_TYPES

JOINT_COMMANDS = {"hinge": "hinge", "ball-socket": "ball_socket", "slider": "slider"}
"""Command-line joint names and the joint names of :data:`kernel.print_in_place.parameters.JOINT_TYPES`."""


def add_joint_parser(commands, common: argparse.ArgumentParser) -> None:
    """Add ``joint`` and its sub-commands, one per joint, to the ``fabkernel`` sub-commands."""
    joint = commands.add_parser("joint", help="build a print-in-place joint and write it")
    joints = joint.add_subparsers(dest="joint", required=True)
    for command, joint_name in JOINT_COMMANDS.items():
        _add_one_joint(joints, command, joint_name, common)


def _add_one_joint(subparsers, command: str, joint_name: str, common: argparse.ArgumentParser) -> None:
    joint_type = JOINT_TYPES[joint_name]
    summary = (joint_type.__doc__ or "").strip().splitlines()[0]
    parser = subparsers.add_parser(command, help=summary, description=summary, parents=[common])
    for name, default, meta in field_info(joint_type):
        unit = f", {meta['unit']}" if meta["unit"] else ""
        shown = "unset" if default is None else default
        parser.add_argument(
            option(name),
            dest=name,
            type=number(name),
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
    parser.set_defaults(joint_name=joint_name, handler=run_joint)


def run_joint(arguments: argparse.Namespace) -> int:
    """Run ``fabkernel joint <name>``; the exit status. ``arguments.reporter`` is the :class:`kernel.cli.progress.Reporter`."""
    joint_type = JOINT_TYPES[arguments.joint_name]
    values = {name: getattr(arguments, name) for name, _, _ in field_info(joint_type)}
    joint = joint_type(**values)
    check_output_paths(arguments.output, arguments.split)
    check_files(arguments, [file for path in arguments.output for file in joint_files(path, arguments.split)])
    with held_interrupts():  # refusals above need no geometry library
        from kernel.joints import write_joint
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
    reporter.result(joint_report(arguments.joint_name, joint, result, written))
    return 0


def joint_report(joint_name: str, joint, result, written: list[Path]) -> dict:
    """What ``joint --json`` prints: the joint, its parameters, body volumes, motion and the files written."""
    motion = result.motion
    return {"joint": joint_name, "parameters": {name: getattr(joint, name) for name, _, _ in field_info(type(joint))},
            "volumes_mm3": {name: float(body.volume) for name, body in result.bodies().items()},
            "motion": {"kind": motion.kind.value, "lower": motion.lower, "upper": motion.upper, "unit": motion.unit},
            "files": [str(path) for path in written]}
