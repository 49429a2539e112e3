"""The command line's argument types and the options several commands share.

argparse types that name the parameter when a value does not parse
(``radius = 'x': must be a number``), the options every command takes
(``--force``, ``--quiet``, ``--json``), and the mesh options of the mesh
commands (``--repair``, ``--max-hole``, ``--scale``, ``--units``). Standard
library and :mod:`kernel.core` only: the parser is built from these before
any geometry library loads.
"""

from __future__ import annotations

import argparse
import math

from kernel.core.limits import UNIT_SCALES

UNITS = {"mm": 1.0, **{unit: UNIT_SCALES[unit] for unit in ("cm", "m", "in")}}
"""``--units``: mm per unit of the mesh file."""


def option(field_name: str) -> str:
    """The long option of a dataclass field: ``leaf_width`` -> ``--leaf-width``."""
    return "--" + field_name.replace("_", "-")


def number(field_name: str):
    """argparse type that names the parameter when a value is not a number."""

    def parse(text: str) -> float:
        try:
            return float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{field_name} = {text!r}: must be a number") from None

    return parse


def numbers(count: int, name: str):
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


def whole_number(field_name: str):
    """argparse type that names the parameter when a value is not a whole number."""

    def parse(text: str) -> int:
        try:
            return int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{field_name} = {text!r}: must be a whole number") from None

    return parse


def grid(text: str) -> tuple[int, int]:
    """argparse type for ``COLUMNSxROWS``, e.g. ``2x2``."""
    try:
        columns, rows = (int(part) for part in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"cavities = {text!r}: must be COLUMNSxROWS, e.g. 2x2") from None
    return columns, rows


def common_options() -> argparse.ArgumentParser:
    """The options every command takes (a parent parser)."""
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--force", action="store_true", help="replace output files that exist (never an input)")
    common.add_argument("--quiet", action="store_true", help="print nothing but errors")
    common.add_argument("--json", action="store_true",
                        help="print the report as JSON to stdout, the only thing printed there (progress stays on stderr)")
    return common


def add_repair_arguments(parser: argparse.ArgumentParser) -> None:
    """``--repair`` and ``--max-hole``: what :func:`kernel.cli.inputs.read_input` repairs."""
    parser.add_argument("--repair", action="store_true",
                        help="merge cracks, fix orientation and fill holes up to --max-hole first (each change is reported)")
    parser.add_argument("--max-hole", type=number("max_hole"), metavar="MM",
                        help="longest hole boundary --repair fills, mm (default: 25 %% of the part's diagonal)")


def add_scale_argument(parser: argparse.ArgumentParser) -> None:
    """``--scale`` and ``--units``: mm per unit of the mesh file (:func:`mesh_scale`)."""
    parser.add_argument("--scale", type=number("scale"), default=1.0, metavar="FACTOR",
                        help="multiply the mesh's coordinates by FACTOR first, to make them mm (25.4 for inches; default: 1)")
    parser.add_argument("--units", choices=sorted(UNITS), help="the unit of the mesh file (sets --scale: cm 10, m 1000, in 25.4)")


def mesh_scale(arguments: argparse.Namespace) -> float:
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
