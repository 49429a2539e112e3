"""The ``fabkernel pour-box`` command: a pour box for a two-part silicone mold (issue 20, item 9).

    fabkernel pour-box master.stl -o master_pour_box --silicone-thickness 10 --sprue-diameter 6 --keys 4

It writes, into the output folder, in the pour pose (up along +z, the box's
floor on z = 0; the report gives the 4x4 map from the master's coordinates):
the box to print (``--rings``: in two rings split at the parting plane), the
master on its sprue to print, and the two silicone halves to look at, each as
STL and 3MF, and a JSON report with the silicone to mix (mL), the box's
inside size, the plane, the keys and the separation check
(:func:`kernel.casting.mold.pour_box.separation_traces`).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from kernel.casting.mold.settings import PourBoxSettings
from kernel.cli.command import held_interrupts
from kernel.cli.inputs import check_files, read_input
from kernel.cli.options import add_repair_arguments, add_scale_argument, number, numbers, whole_number
from kernel.core.errors import GeometryError
from kernel.core.files import all_or_none, atomic_write
from kernel.core.parameters import field_info

if TYPE_CHECKING:
    import trimesh

    from kernel.casting.mold.pour_box import PourBox

SOLID_SUFFIXES = (".stl", ".3mf")
"""Every solid is written in both: STL for any slicer, 3MF for the ones that keep units."""

MM3_PER_ML = 1000.0
"""A millilitre is 1,000 mm^3."""

PARTING_TRACES = ("half_2_up_off_half_1", "half_1_down_off_half_2")
"""The separation paths that must be clear for the halves to part (the others concern the master)."""


def add_pour_box_parser(commands, common: argparse.ArgumentParser) -> None:
    """Add ``pour-box`` to the ``fabkernel`` sub-commands; ``common`` is the parent parser of the
    options every command takes (``--force``, ``--quiet``, ``--json``)."""

    pour = commands.add_parser("pour-box", parents=[common], help="pour box for a two-part silicone mold (STL, 3MF, JSON report)",
                               description="A box around a master held on a sprue, for a two-part silicone mold: the box and "
                               "the master on its sprue to print, the two keyed silicone halves and the silicone to mix.")
    pour.add_argument("mesh", type=Path, help="closed master mesh: .obj .stl .ply .off .3mf (mm)")
    pour.add_argument("-o", "--output", type=Path, help="output folder, created if missing (default: <mesh stem>_pour_box)")
    pour.add_argument("--up", type=numbers(3, "up"), default=(0.0, 0.0, 1.0), help="pour direction x,y,z (default: 0,0,1)")
    pour.add_argument("--sprue-at", type=numbers(3, "sprue_at"), help="x,y,z (mm) the sprue stands over; default: the master's top")
    pour.add_argument("--rings", action="store_true", help="write the box as two rings split at the parting plane")
    add_repair_arguments(pour)
    add_scale_argument(pour)
    for name, default, meta in field_info(PourBoxSettings):
        unit = f" [{meta['unit']}]" if meta["unit"] else ""
        parse = whole_number(name) if meta["unit"] == "" else number(name)
        shown = "the widest section" if default is None else default
        pour.add_argument("--" + name.replace("_", "-"), dest=name, type=parse, default=default, metavar="VALUE",
                          help=f"{meta['description']}{unit} (default: {shown})")
    pour.set_defaults(handler=run_pour_box)


def pour_box_files(out_dir: Path, stem: str, rings: bool = False) -> list[Path]:
    """The files :func:`write_pour_box` writes into ``out_dir``, in the order it writes them."""
    boxes = ["box_ring_1", "box_ring_2"] if rings else ["box"]
    bodies = [*boxes, "master_on_sprue", "silicone_half_1", "silicone_half_2"]
    return [Path(out_dir) / f"{stem}_{body}{suffix}" for body in bodies for suffix in SOLID_SUFFIXES] + [Path(out_dir) / f"{stem}_pour_box.json"]


def _bodies(box: PourBox, rings: bool) -> dict:
    """The solids to write by name, in :func:`pour_box_files` order."""
    boxes = dict(zip(("box_ring_1", "box_ring_2"), box.rings())) if rings else {"box": box.box}
    return {**boxes, "master_on_sprue": box.master_on_sprue, "silicone_half_1": box.half_1, "silicone_half_2": box.half_2}


def _printable(solid, what: str) -> trimesh.Trimesh:
    """``solid`` as STL and 3MF keep it (single precision, repaired before writing:
    :func:`kernel.mesh.io.single_precision_mesh`), checked to stay a closed manifold."""
    from kernel.mesh.io import single_precision_mesh
    from kernel.mesh.manifold import to_arrays

    vertices, faces = to_arrays(solid)
    mesh, problems = single_precision_mesh(vertices, faces)
    if problems:
        raise GeometryError(f"{what} does not survive single precision (STL, 3MF): {'; '.join(problems)}")
    return mesh


def pour_box_report(box: PourBox, traces: dict) -> dict:
    """The pour box's figures (mm, mm^3, mL), JSON-ready; positions in the master's coordinates."""
    from kernel.casting.mold.pour_box import to_master

    settings = box.settings
    silicone, half_1, half_2 = (float(solid.volume()) for solid in (box.silicone, box.half_1, box.half_2))
    up = box.pose[2, :3]
    centres = np.array([box.key_frame.to_world(key.centre[None])[0] for key in box.keys]).reshape(-1, 3)
    return {
        "settings": {name: getattr(settings, name) for name, _, _ in field_info(PourBoxSettings)},
        "up": up.tolist(),
        "pour_pose": box.pose.tolist(),
        "silicone_thickness_mm": settings.silicone_thickness,
        "inside_size_mm": box.inner_size.tolist(),
        "outside_size_mm": (box.inner_size + (2 * settings.wall_thickness, 2 * settings.wall_thickness, settings.wall_thickness)).tolist(),
        "silicone_ml": {"total": silicone / MM3_PER_ML, "half_1": half_1 / MM3_PER_ML, "half_2": half_2 / MM3_PER_ML},
        "volumes_mm3": {"silicone": silicone, "silicone_half_1": half_1, "silicone_half_2": half_2,
                        "master": float(box.master.volume()), "master_on_sprue": float(box.master_on_sprue.volume()),
                        "box": float(box.box.volume())},
        "parting_plane": {"normal": up.tolist(), "offset": box.parting_height - float(box.pose[2, 3]), "chosen": box.parting_chosen,
                          "half_1_pour_depth_mm": box.parting_height - float(box.inner_low[2])},
        "sprue": {"pour_hole": to_master(box.pose, box.sprue_top).tolist(), "bottom": to_master(box.pose, box.sprue_bottom).tolist(),
                  "diameter_mm": settings.sprue_diameter, "sides": settings.sprue_sides},
        "keys": [{"centre": point, "socket_in": "silicone_half_1", "bump_on": "silicone_half_2", "radius_mm": key.radius,
                  "height_mm": key.height, "taper_degrees": key.taper, "clearance_mm": key.clearance}
                 for point, key in zip(to_master(box.pose, centres).tolist(), box.keys)],
        "separation": {name: {"direction": (up * float(trace.direction[2])).tolist(), "samples": len(trace.distances),
                              "largest_interference_mm3": trace.largest_interference, "clear": trace.clear}
                       for name, trace in traces.items()},
        "master_comes_out": "without flexing" if all(trace.clear for trace in traces.values()) else
                            "by flexing the silicone (not proven by translation)",
    }


def write_pour_box(box: PourBox, out_dir: Path, stem: str, report: dict, rings: bool = False) -> list[Path]:
    """Write the solids (STL and 3MF) and ``<stem>_pour_box.json`` into ``out_dir`` (created if
    missing); every solid is checked before anything is written, and a failure leaves none."""
    meshes = {name: _printable(solid, name.replace("_", " ")) for name, solid in _bodies(box, rings).items()}
    with all_or_none([Path(out_dir)]) as written:
        for name, mesh in meshes.items():
            for suffix in SOLID_SUFFIXES:
                atomic_write(Path(out_dir) / f"{stem}_{name}{suffix}",
                             lambda temporary, mesh=mesh, kind=suffix[1:]: mesh.export(temporary, file_type=kind))
        atomic_write(Path(out_dir) / f"{stem}_pour_box.json", lambda temporary: temporary.write_text(json.dumps(report, indent=2)))
    return list(written)


def settings_from_arguments(arguments: argparse.Namespace) -> PourBoxSettings:
    """The checked :class:`PourBoxSettings` of the command line."""
    return PourBoxSettings(**{name: getattr(arguments, name) for name, _, _ in field_info(PourBoxSettings)})


def run_pour_box(arguments: argparse.Namespace) -> int:
    """Run ``fabkernel pour-box``; the exit status. ``arguments.reporter`` is the :class:`kernel.cli.progress.Reporter`."""
    settings = settings_from_arguments(arguments)
    output = arguments.output or Path(f"{arguments.mesh.stem}_pour_box")
    stem = arguments.mesh.stem
    check_files(arguments, pour_box_files(output, stem, arguments.rings), folders=[output])
    mesh = read_input(arguments)
    with held_interrupts():
        from kernel.mold_box import pour_box, separation_traces
    reporter = arguments.reporter
    box = pour_box(mesh.vertices, mesh.faces, settings, up=arguments.up, sprue_at=arguments.sprue_at, progress=reporter.progress)
    reporter.progress(0, 1, "separation check")
    traces = separation_traces(box)
    locked = [name for name in PARTING_TRACES if not traces[name].clear]
    if locked:
        raise GeometryError(f"the silicone halves do not part along up ({', '.join(locked)}); no files written")
    report = {"mesh": str(arguments.mesh), "vertices": len(mesh.vertices), "faces": len(mesh.faces), **pour_box_report(box, traces)}
    reporter.progress(0, 1, "writing")
    written = write_pour_box(box, output, stem, report, arguments.rings)
    millilitres = report["silicone_ml"]
    reporter.say(f"silicone to mix: {millilitres['total']:.1f} mL ({millilitres['half_1']:.1f} mL for half 1 up to the parting "
                 f"plane, {millilitres['half_2']:.1f} mL for half 2); box inside {' x '.join(f'{size:.1f}' for size in box.inner_size)} mm "
                 f"at {settings.silicone_thickness:g} mm of silicone; {len(box.keys)} keys; the master comes out {report['master_comes_out']}")
    for path in written:
        reporter.say(str(path))
    reporter.result(report)
    return 0
