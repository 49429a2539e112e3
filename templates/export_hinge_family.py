"""A parametric export script to copy: a family of hinges to STEP and STL.

Writes one hinge per barrel radius, with the length, leaves and limits
scaled to it, as ``hinge_r<radius>.step`` (two named solids) and
``hinge_r<radius>.stl`` (both bodies, ready to print in place), and prints
each hinge's table parameters. Edit ``RADII``, ``CLEARANCE`` and
``hinge_for`` to make your own family.

    python templates/export_hinge_family.py [output_folder]

SPDX-License-Identifier: LGPL-2.1-or-later
"""

from __future__ import annotations

import sys
from pathlib import Path

from kernel.print_in_place.clearance import minimum_distance
from kernel.brep.export import write_bodies
from kernel.joints import Hinge

RADII = (3.0, 5.0, 8.0)
"""Barrel radii of the family, mm."""

CLEARANCE = 0.3
"""Printer clearance c, mm."""


def hinge_for(radius: float) -> Hinge:
    """The family member of barrel ``radius`` (mm): L = 8 r, leaves 3 r wide, -90..90 deg."""
    return Hinge(
        radius=radius,
        length=8 * radius,
        clearance=CLEARANCE,
        min_angle=-90.0,
        max_angle=90.0,
        leaf_width=3 * radius,
        leaf_thickness=0.6 * radius,
    )


def main(output_folder: Path) -> None:
    output_folder.mkdir(parents=True, exist_ok=True)
    print(f"{'radius':>6} {'n':>3} {'L_k':>7} {'r_P':>6} {'clearance':>9}  files")
    for radius in RADII:
        hinge = hinge_for(radius)
        result = hinge.build()
        stem = output_folder / f"hinge_r{radius:g}"
        files = write_bodies(stem.with_suffix(".step"), result.bodies(), stem.name)
        files += write_bodies(stem.with_suffix(".stl"), result.bodies(), stem.name)
        gap = minimum_distance(result.part_a, result.part_b)
        names = " ".join(path.name for path in files)
        print(f"{radius:6g} {hinge.knuckle_count:3d} {hinge.knuckle_length:7.3f} {hinge.pin_radius:6.2f} {gap:9.4f}  {names}")


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "hinge_family"))
