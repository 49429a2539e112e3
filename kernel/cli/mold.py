"""``fabkernel mold``: the two-piece mold box of a castable mesh, as STL, 3MF and a JSON report.

    fabkernel mold part.obj -o part_mold --wall 8 --keys 4 --cavities 2x2
    fabkernel mold part_castable.obj --state part_castable_castable.json
    fabkernel mold part.obj --deform -o part_mold

The cut plane and removal directions are searched, given (``--plane``), read
from a ``castable`` report (``--state``) or come from a deformation
(``--deform``); :func:`kernel.mold_box.make_mold` then builds the mold and
proves that it opens. One option per field of :class:`MoldBox` (light); the
handler imports the mold façade when it runs.
"""

from __future__ import annotations

import argparse
import json
from contextlib import contextmanager
from pathlib import Path

from kernel.casting.mold.file_names import mold_files
from kernel.casting.mold.settings import MoldBox
from kernel.cli.castable import add_deform_arguments, deform, write_cast
from kernel.cli.command import held_interrupts
from kernel.cli.inputs import check_files, read_input
from kernel.cli.options import add_repair_arguments, add_scale_argument, grid, number, numbers, option, whole_number
from kernel.core.files import all_or_none
from kernel.core.limits import size_text
from kernel.core.parameters import field_info

MOLD_GRID_FIELDS = ("columns", "rows")
"""MoldBox fields set together by ``--cavities``."""

CASTABLE_REPORT_KEYS = ("castable", "plane", "direction_1", "direction_2", "tolerance", "castability_energy_by_run")
"""What makes a JSON file a report of ``fabkernel castable`` (``mold --state``)."""


def add_mold_parser(commands, common: argparse.ArgumentParser) -> None:
    """Add ``mold`` to the ``fabkernel`` sub-commands."""
    mold = commands.add_parser("mold", help="two-piece mold box of a castable mesh (STL, 3MF, JSON report)", parents=[common])
    mold.add_argument("mesh", type=Path, help="closed mesh: .obj .stl .ply .off .3mf (mm)")
    mold.add_argument("-o", "--output", type=Path, help="output folder, created if missing (default: <mesh stem>_mold)")
    mold.add_argument("--plane", type=numbers(4, "plane"), help="cut plane nx,ny,nz,offset (n.x = offset, mm); default: the optimal plane")
    mold.add_argument("--state", type=Path, metavar="REPORT",
                      help="the JSON report of `fabkernel castable` (<stem>_castable.json): its plane, removal directions and tolerance")
    mold.add_argument("--cavities", type=grid, default=(1, 1), metavar="CxR", help="cavities: C side by side, R stacked along the pour direction (default: 1x1)")
    mold.add_argument("--pour", type=numbers(3, "pour"), help="pour direction x,y,z (projected on the plane); default: +z, or the longest in-plane axis for a horizontal plane")
    mold.add_argument("--spout", type=numbers(3, "spout"), help="x,y,z (mm) near which the spout leaves the parting line; default: its highest point")
    add_repair_arguments(mold)
    add_scale_argument(mold)
    mold.add_argument("--deform", action="store_true", help="first deform the shape until it is castable (as `fabkernel castable`); "
                      "the deformed cast goes into the output folder as <mesh stem>_castable.obj")
    add_deform_arguments(mold)
    for name, default, meta in field_info(MoldBox):
        if name in MOLD_GRID_FIELDS:
            continue
        unit = f" [{meta['unit']}]".replace("%", "%%") if meta["unit"] else ""  # argparse formats help with %
        parse = whole_number(name) if meta["unit"] == "" else number(name)
        mold.add_argument(option(name), dest=name, type=parse, default=default, metavar="VALUE",
                          help=f"{meta['description']}{unit} (default: {default})")
    mold.set_defaults(handler=run_mold)


def castable_report(path: Path) -> dict:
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


def _given_state(arguments: argparse.Namespace, mesh):
    """The :class:`CastState` of ``--state`` (the castable report's plane, directions, tolerance) with
    the vertices near its plane snapped onto it (:func:`kernel.mold_box.snap_to_plane`)."""
    from kernel.mold_box import CastState, snap_to_plane

    given = castable_report(arguments.state)
    vertices, moved = snap_to_plane(mesh.vertices, given["normal"], given["offset"])
    if moved:
        arguments.reporter.say(f"snapped {moved} vertices within rounding of the plane onto it")
    return CastState(vertices, mesh.faces, given["normal"], given["offset"], given["direction_1"], given["direction_2"], given["tolerance"])


def _check_mold_options(arguments: argparse.Namespace) -> None:
    """``--state`` goes with neither ``--plane`` nor ``--deform``; ValueError otherwise."""
    if arguments.state is not None and (arguments.plane is not None or arguments.deform):
        other = "--plane" if arguments.plane is not None else "--deform"
        raise ValueError(f"state {str(arguments.state)!r}: --state gives the plane and directions, so it can't go with {other}; "
                         "drop one of them")


def deformed_cast_file(output: Path, stem: str) -> Path:
    """The deformed cast ``mold --deform`` writes beside the mold: ``<output>/<stem>_castable.obj``."""
    return Path(output) / f"{stem}_castable.obj"


def _proven_mold(arguments: argparse.Namespace, mesh, box: MoldBox):
    """The :class:`kernel.mold_box.ProvenMold` the arguments ask for, and the deformation job (or None)."""
    from kernel.mold_box import make_mold

    job, state, plane = None, None, arguments.plane
    if arguments.deform:
        job = deform(arguments, mesh)
        state = job.deformation.state
        if not job.deformation.castable:
            raise ValueError(f"the deformation did not make it castable (energy {job.deformation.energy:.3g} at tau {state.tolerance}"
                             f"{''.join('; ' + limitation for limitation in job.deformation.limitations)}); no mold written; "
                             "`fabkernel castable` writes its best result to look at")
        plane = None
    elif arguments.state is not None:
        state = _given_state(arguments, mesh)
    proven = make_mold(mesh.vertices, mesh.faces, box, plane=plane, state=state, up=arguments.pour, spout_at=arguments.spout,
                       seed=arguments.seed, progress=arguments.reporter.progress)
    if proven.snapped:
        arguments.reporter.say(f"snapped {proven.snapped} vertices within rounding of the plane onto it")
    return proven, job


def run_mold(arguments: argparse.Namespace) -> int:
    """Run ``fabkernel mold``; the exit status. ``arguments.reporter`` is the :class:`kernel.cli.progress.Reporter`."""
    from kernel.core.optional import require_extra

    values = {name: getattr(arguments, name) for name, _, _ in field_info(MoldBox) if name not in MOLD_GRID_FIELDS}
    box = MoldBox(**values, columns=arguments.cavities[0], rows=arguments.cavities[1])
    _check_mold_options(arguments)
    output = arguments.output or Path(f"{arguments.mesh.stem}_mold")
    if arguments.deform:
        require_extra("deform")
    cast_file = deformed_cast_file(output, arguments.mesh.stem)
    check_files(arguments, mold_files(output, arguments.mesh.stem) + ([cast_file] if arguments.deform else []), folders=[output])
    if arguments.state is not None:
        castable_report(arguments.state)  # a wrong file is refused before any work
    mesh = read_input(arguments)
    with held_interrupts():
        from kernel.mold_box import mold_report, write_mold
    with _sizes_named(mesh.vertices):
        proven, job = _proven_mold(arguments, mesh, box)
    mold, traces = proven.mold, proven.traces
    report = {"mesh": str(arguments.mesh), "vertices": len(mesh.vertices), "faces": len(mesh.faces), **mold_report(mold, traces)}
    if job is not None:
        report["deformation"] = {**job.report(), "cast": str(cast_file)}
    reporter = arguments.reporter
    reporter.progress(0, 1, "writing")
    with all_or_none([output]) as written:
        write_mold(mold, output, arguments.mesh.stem, report)
        if job is not None:
            write_cast(cast_file, job.deformation.state)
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

