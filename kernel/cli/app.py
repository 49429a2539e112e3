"""The ``fabkernel`` command line (also ``python -m kernel``): the parser and :func:`main`.

    fabkernel joint hinge --radius 5 --length 40 -o hinge.step -o hinge.stl
    fabkernel mold part.obj -o part_mold --wall 8 --keys 4 --cavities 2x2

Every rule (parameters, input files, output files: see
:mod:`kernel.cli.paths`) is checked before any work: a broken one prints the
rule and exits with status 2, nothing written. Kernel or export failures and
running out of memory exit with 1, Ctrl-C with 130, never with a traceback
and never leaving a partial file. ``--force`` replaces existing outputs,
``--quiet`` prints only errors, ``--json`` prints the report to stdout
(:mod:`kernel.cli.progress`). The parser is built from light modules only;
each command's module (:mod:`kernel.cli.joint`, ``analyze``, ``mold``,
``castable``, ``ribs``, ``pour_box``, ``demo``) imports what it runs in its handler.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from kernel import __version__
from kernel.cli.analyze import add_analyze_parser
from kernel.cli.castable import add_castable_parser
from kernel.cli.command import EXIT_FAILURE, EXIT_INTERRUPTED, EXIT_USAGE
from kernel.cli.demo import add_demo_parser
from kernel.cli.joint import add_joint_parser
from kernel.cli.mold import add_mold_parser
from kernel.cli.options import common_options
from kernel.cli.pour_box import add_pour_box_parser
from kernel.cli.progress import Reporter
from kernel.cli.ribs import add_ribs_parser
from kernel.core.errors import GeometryError
from kernel.print_in_place.openscad import OpenScadError


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``fabkernel``."""
    parser = argparse.ArgumentParser(prog="fabkernel", description="Turns shapes into things that can be made.")
    parser.add_argument("--version", action="version", version=f"fabkernel {__version__}")
    common = common_options()
    commands = parser.add_subparsers(dest="command", required=True)
    add_joint_parser(commands, common)
    add_analyze_parser(commands, common)
    add_mold_parser(commands, common)
    add_castable_parser(commands, common)
    add_ribs_parser(commands, common)
    add_pour_box_parser(commands, common)
    add_demo_parser(commands, common)
    return parser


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
