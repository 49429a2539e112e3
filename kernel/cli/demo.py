"""``fabkernel demo``: every joint in every format, and a mold, with their measured figures.

Builds the three joints of thesis ch. 2 at demonstration parameters, writes
each as STEP, BREP, STL (one file and one per body) and OpenSCAD, and
measures what a designer checks first: body volumes, the minimum clearance
between the bodies (OCCT distance query) and the motion range.

Then it makes the two-piece mold of the built-in sample figurine
(:mod:`kernel.samples.figurine`): the optimal cut plane from the castability
analysis, the mold box with spout, vents, slits and keys, the demolding
proof, and the halves as STL and 3MF with the JSON report and a picture.

Last, the optimized shelf of thesis ch. 3 (:func:`kernel.samples.shells.shelf`):
its stress-optimal ribs as STEP, STL and 3MF with the pictures and report.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

from kernel.casting.mold.file_names import mold_files
from kernel.casting.mold.settings import MoldBox
from kernel.cli.command import EXIT_FAILURE, held_interrupts
from kernel.core.files import all_or_none, atomic_write
from kernel.core.progress import Progress
from kernel.print_in_place.motion import Motion
from kernel.print_in_place.output import joint_files
from kernel.print_in_place.parameters import BallSocket, Hinge, Slider

DEMO_JOINTS: dict[str, object] = {
    "hinge": Hinge(radius=5.0, length=40.0, clearance=0.3, min_angle=-90.0, max_angle=90.0),
    "ball_socket": BallSocket(),
    "slider": Slider(),
}
"""The demonstration joints, by joint name."""


@dataclass(frozen=True)
class DemoRow:
    """Figures of one demonstrated joint (volumes in mm^3, clearance in mm)."""

    name: str
    volume_a: float
    volume_b: float
    clearance: float
    motion: Motion
    files: tuple[Path, ...]


JOINT_FORMATS = ((".step", False), (".brep", False), (".stl", False), (".stl", True), (".scad", False))
"""The files of each demo joint: (suffix, one STL per body)."""

MOLD_STEM = "figurine"
RIBS_SOLIDS = tuple(f"shelf_ribs{suffix}" for suffix in (".step", ".stl", ".3mf"))
"""The names of the demo's reinforced shelf solids."""


def demo_files(out_dir: Path) -> list[Path]:
    """Every file ``fabkernel demo`` writes into ``out_dir``: the joints', the mold's and the shelf's."""
    out_dir = Path(out_dir)
    joints = [file for name in DEMO_JOINTS for suffix, split in JOINT_FORMATS
              for file in joint_files(out_dir / f"{name}{suffix}", split)]
    mold = [out_dir / f"{MOLD_STEM}.stl", *mold_files(out_dir, MOLD_STEM)]
    with held_interrupts():
        from kernel.shell_ribs import reinforcement_files
    return [*joints, *mold, *reinforcement_files([out_dir / name for name in RIBS_SOLIDS])]


def run_demo(out_dir: Path, progress: Progress | None = None) -> list[DemoRow]:
    """Build, measure and write every demo joint into ``out_dir`` (created if missing)."""
    with held_interrupts():
        from kernel.joints import minimum_distance, write_joint
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rows = []
    for index, (name, joint) in enumerate(DEMO_JOINTS.items()):
        if progress is not None:
            progress(index, len(DEMO_JOINTS), f"building {name}")
        result = joint.build()
        files = [file for suffix, split in JOINT_FORMATS
                 for file in write_joint(out_dir / f"{name}{suffix}", name, joint, result, split_stl=split)]
        clearance = minimum_distance(result.part_a, result.part_b)
        rows.append(DemoRow(name, result.part_a.volume, result.part_b.volume, clearance, result.motion, tuple(files)))
    if progress is not None:
        progress(len(DEMO_JOINTS), len(DEMO_JOINTS), "done")
    return rows


def format_table(rows: list[DemoRow]) -> str:
    """Plain-text table of the demo rows, one line per joint."""
    header = ("joint", "volume A mm3", "volume B mm3", "min clearance mm", "motion", "files")
    lines = [
        (
            row.name,
            f"{row.volume_a:.1f}",
            f"{row.volume_b:.1f}",
            f"{row.clearance:.4f}",
            f"{row.motion.kind.value} {row.motion.lower:.1f}..{row.motion.upper:.1f} {row.motion.unit}",
            " ".join(path.name for path in row.files),
        )
        for row in rows
    ]
    widths = [max(len(line[column]) for line in [header, *lines]) for column in range(len(header))]
    return "\n".join("  ".join(cell.ljust(width) for cell, width in zip(line, widths)).rstrip() for line in [header, *lines])


DEMO_MOLD_BOX = MoldBox(vents=2)
"""The demonstration mold: default walls, spout, slits and 4 keys, plus 2 vents."""


@dataclass(frozen=True)
class MoldDemo:
    """Figures of the demonstrated mold (mm, mm^3) and its files."""

    energy: float
    block_size: tuple[float, float, float]
    volume_half_1: float
    volume_half_2: float
    cavity_volume: float
    minimum_wall: float
    demolding_clear: bool
    files: tuple[Path, ...]


def run_mold_demo(out_dir: Path, progress: Progress | None = None) -> MoldDemo:
    """Mold the sample figurine at its optimal plane into ``out_dir`` (created if missing)."""
    with held_interrupts():
        import trimesh

        from kernel.mold_box import make_mold, mold_report, write_mold
        from kernel.samples.figurine import figurine
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    vertices, faces = figurine()
    cast_file = atomic_write(out_dir / f"{MOLD_STEM}.stl",
                             lambda temporary: trimesh.Trimesh(vertices, faces).export(temporary, file_type="stl"))
    proven = make_mold(vertices, faces, DEMO_MOLD_BOX, progress=progress)
    mold, traces = proven.mold, proven.traces
    report = mold_report(mold, traces)
    files = (cast_file, *write_mold(mold, out_dir, MOLD_STEM, report))
    volumes = report["volumes_mm3"]
    return MoldDemo(proven.search.energy, tuple(report["block_size_mm"]), volumes["half_1"], volumes["half_2"], volumes["cavities"],
                    report["minimum_wall_mm"], all(trace.clear for trace in traces.values()), files)


def format_mold(demo: MoldDemo) -> str:
    """Two plain-text lines about the demonstrated mold."""
    size = " x ".join(f"{value:.1f}" for value in demo.block_size)
    return (f"figurine mold: energy {demo.energy:.3g}, block {size} mm, halves {demo.volume_half_1:.0f} + {demo.volume_half_2:.0f} mm3, "
            f"cavity {demo.cavity_volume:.0f} mm3, minimum wall {demo.minimum_wall:.2f} mm, "
            f"demolding proof {'clear' if demo.demolding_clear else 'FAILED'}\n"
            f"files: {' '.join(path.name for path in demo.files)}")


@dataclass(frozen=True)
class RibsDemo:
    """Figures of the demonstrated shelf reinforcement (mm^3, mm, seconds) and its files."""

    rib_volume: float
    shell_volume: float
    brep_volume: float
    mesh_volume: float
    min_feature: float
    largest_stress_ratio: float
    cells: int
    seconds: float
    files: tuple[Path, ...]


def run_ribs_demo(out_dir: Path, progress: Progress | None = None) -> RibsDemo:
    """Reinforce the sample shelf and write its solids, pictures and report into ``out_dir`` (created if missing)."""
    with held_interrupts():
        from kernel.shell_ribs import reinforce, shelf, write_reinforcement
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    result = reinforce(shelf(), progress=progress)
    outputs = [out_dir / name for name in RIBS_SOLIDS]
    files, report = write_reinforcement(result, outputs)
    return RibsDemo(report["rib_volume_mm3"], report["shell_volume_mm3"], report["brep_volume_mm3"],
                    report["mesh_volume_mm3"], report["min_feature_mm"], report["largest_stress_over_allowed"],
                    report["network"]["cells"], result.total_seconds, tuple(files))


def format_ribs(demo: RibsDemo) -> str:
    """Two plain-text lines about the demonstrated shelf."""
    return (f"shelf ribs: {demo.rib_volume:.0f} mm3 of ribs on a {demo.shell_volume:.0f} mm3 shell, {demo.cells} cells, "
            f"largest stress {demo.largest_stress_ratio:.4f} of the allowed; solids {demo.brep_volume:.0f} mm3 (STEP), "
            f"{demo.mesh_volume:.0f} mm3 (mesh), nothing thinner than {demo.min_feature:g} mm; "
            f"optimized in {demo.seconds:.1f} s\n"
            f"files: {' '.join(path.name for path in demo.files)}")


def add_demo_parser(commands, common: argparse.ArgumentParser) -> None:
    """Add ``demo`` to the ``fabkernel`` sub-commands."""
    demo = commands.add_parser("demo", help="write every joint in every format, the sample figurine's mold and the optimized shelf, "
                               "and print their figures", parents=[common])
    demo.add_argument("-o", "--output", type=Path, default=Path("fabkernel_demo"), help="output folder (default: fabkernel_demo)")
    demo.set_defaults(handler=run_demo_command)


def run_demo_command(arguments: argparse.Namespace) -> int:
    """Run ``fabkernel demo``; the exit status (1 unless the mold opens and the shelf holds)."""
    from kernel.cli.inputs import check_files
    from kernel.core.optional import require_extra

    require_extra("ribs")  # the demo's last part, the optimized shelf
    check_files(arguments, demo_files(arguments.output), folders=[arguments.output])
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
