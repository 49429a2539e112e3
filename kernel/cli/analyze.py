"""``fabkernel analyze``: castability of a mesh for a two-piece mold, as a JSON report and two pictures.

    fabkernel analyze part.obj --plane 0,0,1,0 -o part_analysis.json

The handler imports the analysis (seeds 000 and 002) when it runs.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from kernel.cli.command import held_interrupts
from kernel.cli.inputs import check_files, read_input
from kernel.cli.options import add_repair_arguments, add_scale_argument, number, numbers
from kernel.core.files import all_or_none, atomic_write

REPORT_SUFFIX = ".json"
"""The suffix of every JSON report (``analyze -o``)."""


def add_analyze_parser(commands, common: argparse.ArgumentParser) -> None:
    """Add ``analyze`` to the ``fabkernel`` sub-commands."""
    analyze = commands.add_parser("analyze", help="castability of a mesh for a two-piece mold (JSON report)", parents=[common])
    analyze.add_argument("mesh", type=Path, help="closed mesh: .obj .stl .ply .off .3mf (mm)")
    analyze.add_argument("-o", "--output", type=Path, help="report file, .json; the pictures <stem>_removability.png and "
                         "<stem>_gauss_sphere.png go beside it (default: <mesh stem>_analysis.json here)")
    analyze.add_argument("--plane", type=numbers(4, "plane"), help="cut plane nx,ny,nz,offset (n.x = offset, mm); default: the optimal plane")
    analyze.add_argument("--direction", type=numbers(3, "direction"), action="append",
                         help="x,y,z to test for castability; repeat; default: principal axes, the largest faces' normals and 64 sampled directions")
    analyze.add_argument("--tolerance", type=number("tolerance"), default=0.0, help="tau of the removability condition N.d >= tau (default: 0)")
    analyze.add_argument("--exact", action="store_true", help="test the exact candidate directions of seed 002 §4.2 (parts up to 5,000 faces)")
    add_repair_arguments(analyze)
    add_scale_argument(analyze)
    analyze.set_defaults(handler=run_analyze)


def analysis_files(report: Path) -> list[Path]:
    """The files ``analyze`` writes: the pictures of :func:`kernel.casting.analysis.report.write_pictures`, then the report."""
    stem = report.with_suffix("")
    return [stem.with_name(f"{stem.name}_{name}.png") for name in ("removability", "gauss_sphere")] + [report]


def run_analyze(arguments: argparse.Namespace) -> int:
    """Run ``fabkernel analyze``; the exit status. ``arguments.reporter`` is the :class:`kernel.cli.progress.Reporter`."""
    output = arguments.output or Path(f"{arguments.mesh.stem}_analysis.json")
    files = analysis_files(output)
    check_files(arguments, files)
    if output.suffix.lower() != REPORT_SUFFIX:
        raise ValueError(f"output {str(output)!r}: the report is JSON, so its name must end in {REPORT_SUFFIX}; "
                         f"e.g. -o {output.with_suffix(REPORT_SUFFIX).name}")
    mesh = read_input(arguments)
    with held_interrupts():
        from kernel.casting.analysis.report import analyze, write_pictures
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
