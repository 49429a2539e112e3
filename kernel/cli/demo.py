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

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import trimesh

from kernel.casting.analysis.search import best_state
from kernel.print_in_place.clearance import minimum_distance
from kernel.casting.mold.demolding import mold_demolding
from kernel.brep.export import atomic_write
from kernel.samples.figurine import figurine
from kernel.print_in_place.output import joint_files, write_joint
from kernel.print_in_place.joint_solids import BallSocket, Hinge, Motion, Slider
from kernel.casting.mold.box import MoldBox, build_mold
from kernel.casting.mold.output import mold_files, mold_report, write_mold
from kernel.reinforcement.output import reinforcement_files, write_reinforcement
from kernel.reinforcement.pipeline import reinforce
from kernel.samples.shells import shelf
from kernel.core.progress import Progress

"""``progress(done, total, message)``: called before each step of a long job."""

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
    return [*joints, *mold, *reinforcement_files([out_dir / name for name in RIBS_SOLIDS])]


def run_demo(out_dir: Path, progress: Progress | None = None) -> list[DemoRow]:
    """Build, measure and write every demo joint into ``out_dir`` (created if missing)."""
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
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    vertices, faces = figurine()
    cast_file = atomic_write(out_dir / f"{MOLD_STEM}.stl",
                             lambda temporary: trimesh.Trimesh(vertices, faces).export(temporary, file_type="stl"))
    result = best_state(vertices, faces, progress=progress)
    mold = build_mold(result.state, DEMO_MOLD_BOX, progress=progress)
    traces = mold_demolding(mold)
    report = mold_report(mold, traces)
    files = (cast_file, *write_mold(mold, out_dir, MOLD_STEM, report))
    volumes = report["volumes_mm3"]
    return MoldDemo(result.energy, tuple(report["block_size_mm"]), volumes["half_1"], volumes["half_2"], volumes["cavities"],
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
