"""``fabkernel demo``: every joint in every format, with its measured figures.

Builds the three joints of thesis ch. 2 at demonstration parameters, writes
each as STEP, BREP, STL (one file and one per body) and OpenSCAD, and
measures what a designer checks first: body volumes, the minimum clearance
between the bodies (OCCT distance query) and the motion range.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from kernel.clearance import minimum_distance
from kernel.joint_output import write_joint
from kernel.joints import BallSocket, Hinge, Motion, Slider

Progress = Callable[[int, int, str], None]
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


def run_demo(out_dir: Path, progress: Progress | None = None) -> list[DemoRow]:
    """Build, measure and write every demo joint into ``out_dir`` (created if missing)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rows = []
    for index, (name, joint) in enumerate(DEMO_JOINTS.items()):
        if progress is not None:
            progress(index, len(DEMO_JOINTS), f"building {name}")
        result = joint.build()
        files = [
            *write_joint(out_dir / f"{name}.step", name, joint, result),
            *write_joint(out_dir / f"{name}.brep", name, joint, result),
            *write_joint(out_dir / f"{name}.stl", name, joint, result),
            *write_joint(out_dir / f"{name}.stl", name, joint, result, split_stl=True),
            *write_joint(out_dir / f"{name}.scad", name, joint, result),
        ]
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
