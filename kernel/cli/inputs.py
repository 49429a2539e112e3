"""What the mesh commands check and read before any kernel stage.

:func:`check_files` applies the file rules (:mod:`kernel.cli.paths`) to a
command's inputs and outputs; :func:`read_input` reads the input mesh,
repairs it if asked, scales it to mm and checks it against the limits of
the work (:mod:`kernel.core.limits`) and for crossing faces. The mesh
libraries are imported inside the functions, so the parser stays light.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from kernel.casting.deformation.settings import DeformSettings
from kernel.cli.command import held_interrupts
from kernel.cli.options import mesh_scale
from kernel.cli.paths import check_inputs, check_outputs, referenced_files
from kernel.core.limits import (
    check_castable_faces,
    check_mold_faces,
    check_part_size,
    part_size,
    scale_advice,
    unit_warning,
)


def check_files(arguments: argparse.Namespace, outputs: list[Path], folders: Sequence[Path] = ()) -> None:
    """The inputs exist and the outputs may be written (:mod:`kernel.cli.paths`); ValueError otherwise."""
    inputs = referenced_files(arguments) + ([arguments.state] if getattr(arguments, "state", None) else [])
    check_inputs(inputs)
    check_outputs(outputs, inputs, arguments.force, folders)


def deform_settings(arguments: argparse.Namespace) -> DeformSettings:
    """The deformation's settings from ``--max-runs``, ``--smoothing`` and ``--deform-tolerance`` (checked)."""
    return DeformSettings(max_runs=arguments.max_runs, smoothing_strength=arguments.smoothing, tolerance=arguments.deform_tolerance)


def deforms(arguments: argparse.Namespace) -> bool:
    """Whether the command deforms its input: ``castable``, or ``mold --deform``."""
    return arguments.command == "castable" or getattr(arguments, "deform", False)


def read_input(arguments: argparse.Namespace):
    """The input mesh (a ``trimesh.Trimesh``), repaired if asked, scaled to mm (``--scale``), and checked
    before any kernel stage: the deformation's settings and face count, the part's size and a mold's
    face count (:mod:`kernel.core.limits`), and crossing faces."""
    scale = mesh_scale(arguments)
    if getattr(arguments, "suggest_pins", 0):
        with held_interrupts():
            from kernel.casting.deformation.pins import check_suggestion_count
        check_suggestion_count(arguments.suggest_pins, "suggest_pins")
    if deforms(arguments):
        deform_settings(arguments)
    with held_interrupts():  # the rules above need no mesh library
        import trimesh

        from kernel.mesh.io import check_self_intersections, read_mesh
    mesh = read_mesh(arguments.mesh, repair=arguments.repair, repair_option="--repair",
                     max_hole=arguments.max_hole, max_hole_option="--max-hole")
    file_size = part_size(mesh.vertices)  # in the file's own units: the factors suggested are for it
    if scale != 1.0:
        mesh = trimesh.Trimesh(mesh.vertices * scale, mesh.faces, process=False, metadata=mesh.metadata)
    check_part_size(mesh.vertices, "scale", scale, scale_advice(file_size))
    warning = unit_warning(part_size(mesh.vertices), file_size)
    if warning:
        arguments.reporter.say(f"warning: {warning}")
    if deforms(arguments):
        check_castable_faces(len(mesh.faces))
    if arguments.command == "mold":
        columns, rows = arguments.cavities
        check_mold_faces(len(mesh.faces), columns * rows)
    mesh = check_self_intersections(mesh, arguments.mesh.name, arguments.repair, "--repair")
    for change in mesh.metadata.get("repairs", []):
        arguments.reporter.say(f"repair: {change}")
    return mesh
