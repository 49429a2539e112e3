"""``fabkernel castable``: deform a closed mesh until a two-piece mold can cast it (seed 000).

    fabkernel castable part.obj -o part_castable.obj --pin 0,0,10

Writes the deformed mesh, its displacement picture and a JSON report; the
deformation's options and the cast writer are shared with ``mold --deform``.
The deformation (scipy, numba) is imported inside the handlers.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from kernel.casting.deformation.settings import DeformSettings
from kernel.cli.command import EXIT_FAILURE, held_interrupts
from kernel.cli.inputs import check_files, deform_settings, read_input
from kernel.cli.options import add_repair_arguments, add_scale_argument, number, numbers, whole_number
from kernel.core.files import all_or_none, atomic_write

FULL_PRECISION_DIGITS = 17
"""Decimals of the coordinates of a cast written as text (OBJ, OFF): every float64
coordinate then reads back within 1e-17 mm, so the parting line stays on the plane.
trimesh's default of 8 decimals left it up to 5e-9 mm off a tilted plane, and the
mold's halves then came out with slivers that single precision could not keep."""

SINGLE_PRECISION_SUFFIXES = (".stl", ".ply", ".3mf")
"""Formats that store coordinates as float32 (trimesh writes PLY in float32 too)."""


def add_deform_arguments(parser: argparse.ArgumentParser) -> None:
    """The deformation's options, of ``castable`` and ``mold --deform``."""
    parser.add_argument("--pin", type=numbers(3, "pin"), action="append", help="x,y,z (mm) to hold on the cut plane; repeat")
    parser.add_argument("--suggest-pins", type=whole_number("suggest_pins"), default=0, metavar="N", help="also pin N suggested medial points (default: 0)")
    parser.add_argument("--weight-faces", type=Path, help="file of face indices to keep stiff, one per line (repeat an index to weigh it more)")
    parser.add_argument("--max-runs", type=whole_number("max_runs"), default=DeformSettings().max_runs, help=f"budget of elastoplastic runs (default: {DeformSettings().max_runs})")
    parser.add_argument("--smoothing", type=number("smoothing"), default=DeformSettings().smoothing_strength, help=f"rotation smoothing gamma, 0..1 (default: {DeformSettings().smoothing_strength})")
    parser.add_argument("--deform-tolerance", type=number("deform_tolerance"), default=DeformSettings().tolerance, help=f"tau of the post-processing (default: {DeformSettings().tolerance})")
    parser.add_argument("--seed", type=whole_number("seed"), default=0, help="seed of the plane search and the suggested pins: the same seed, the same plane (default: 0)")


def add_castable_parser(commands, common: argparse.ArgumentParser) -> None:
    """Add ``castable`` to the ``fabkernel`` sub-commands."""
    castable = commands.add_parser("castable", help="deform a closed mesh until a two-piece mold can cast it (seed 000)",
                                   parents=[common])
    castable.add_argument("mesh", type=Path, help="closed mesh: .obj .stl .ply .off .3mf (mm)")
    castable.add_argument("-o", "--output", type=Path, help="deformed mesh, format by suffix (default: <mesh stem>_castable.obj)")
    castable.add_argument("--plane", type=numbers(4, "plane"), help="cut plane nx,ny,nz,offset (n.x = offset, mm); default: the optimal plane")
    add_repair_arguments(castable)
    add_scale_argument(castable)
    add_deform_arguments(castable)
    castable.set_defaults(handler=run_castable)


def read_marks(path: Path, faces: int):
    """Importance marks per face, ``(faces,)`` int, from a file of face indices (one per line; a repeated index marks it again)."""
    import numpy as np

    try:
        indices = [int(line) for line in path.read_text().split()]
    except OSError as err:
        raise ValueError(f"weight faces {path}: can't be read ({err.strerror}); it must be a file of face indices, one per line") from None
    except (ValueError, UnicodeDecodeError) as err:
        bad = str(err).split(": ")[-1] if isinstance(err, ValueError) else "binary data"
        raise ValueError(f"weight faces {path}: {bad} is not a whole number; it must be a file of face indices, one per line") from None
    if indices and (min(indices) < 0 or max(indices) >= faces):
        raise ValueError(f"weight faces {path}: indices must be in 0..{faces - 1}")
    return np.bincount(np.array(indices, dtype=np.int64), minlength=faces)


def deform(arguments: argparse.Namespace, mesh):
    """The castability deformation the arguments ask for (``castable`` and ``mold --deform``): a
    :class:`kernel.casting.deformation.job.CastableJob`."""
    with held_interrupts():
        from kernel.casting.deformation.job import deform_to_castable
        from kernel.casting.deformation.pins import suggested_pins
    settings = deform_settings(arguments)
    marks = None if arguments.weight_faces is None else read_marks(arguments.weight_faces, len(mesh.faces))
    pins = [list(point) for point in arguments.pin or []]
    if arguments.suggest_pins:
        pins += suggested_pins(mesh.vertices, mesh.faces, count=arguments.suggest_pins, seed=arguments.seed).tolist()
    return deform_to_castable(mesh.vertices, mesh.faces, arguments.plane, pins, marks, settings,
                              progress=arguments.reporter.progress, seed=arguments.seed)


def _single_precision_cast(state):
    """The cast as a single-precision file keeps it (:func:`kernel.mesh.io.single_precision_mesh`,
    repaired before writing) and what rounding broke: closedness and manifoldness and,
    for a castable state, castability (after snapping onto the plane, as ``mold`` does
    when it reads the file). Returns ``(trimesh.Trimesh, list of str)``."""
    from kernel.casting.analysis.castability import is_castable, snap_to_plane
    from kernel.mesh.io import single_precision_mesh

    rounded, problems = single_precision_mesh(state.vertices, state.faces)
    if problems or not is_castable(state.with_(tolerance=0.0)):
        return rounded, problems
    snapped, _ = snap_to_plane(rounded.vertices, state.plane_normal, state.plane_offset)
    if not is_castable(state.with_(vertices=snapped, faces=rounded.faces, tolerance=0.0)):
        return rounded, ["no longer castable: rounding turned faces against their removal direction"]
    return rounded, []


def write_cast(path: Path, state) -> Path:
    """Write the cast of ``state`` (a :class:`kernel.casting.analysis.castability.CastState`) to ``path``
    (format by suffix): text formats at :data:`FULL_PRECISION_DIGITS`, single-precision ones as they will be
    read back, and only if that keeps the cast closed, manifold and castable (GeometryError before
    anything is written otherwise)."""
    import trimesh

    from kernel.core.errors import GeometryError

    kind = path.suffix.lower()[1:]
    if path.suffix.lower() in SINGLE_PRECISION_SUFFIXES:
        rounded, problems = _single_precision_cast(state)
        if problems:
            raise GeometryError(f"output {path}: the cast does not survive the single precision of {path.suffix} "
                                f"({'; '.join(problems)}); write it as .obj or .off (full precision)")
        return atomic_write(path, lambda temporary: rounded.export(temporary, file_type=kind))
    mesh = trimesh.Trimesh(state.vertices, state.faces, process=False)
    return atomic_write(path, lambda temporary: mesh.export(temporary, file_type=kind, digits=FULL_PRECISION_DIGITS))


def castable_files(output: Path) -> list[Path]:
    """The files ``castable`` writes: the deformed mesh, its displacement picture and its report."""
    return [output, output.with_name(f"{output.stem}_displacement.png"), output.with_name(f"{output.stem}_castable.json")]


def run_castable(arguments: argparse.Namespace) -> int:
    """Run ``fabkernel castable``; the exit status (1 when the best result is not castable)."""
    from kernel.core.optional import require_extra

    output = arguments.output or Path(f"{arguments.mesh.stem}_castable.obj")
    require_extra("deform")
    check_files(arguments, castable_files(output))
    with held_interrupts():
        from kernel.mesh.io import MESH_SUFFIXES
    if output.suffix.lower() not in MESH_SUFFIXES:
        raise ValueError(f"output {output}: unknown format {output.suffix!r}; use one of {', '.join(MESH_SUFFIXES)}")
    mesh = read_input(arguments)
    job = deform(arguments, mesh)
    with held_interrupts():
        from kernel.casting.deformation.job import write_displacement_picture
    state = job.deformation.state
    report = {"mesh": str(arguments.mesh), "output": str(output), **job.report()}
    reporter = arguments.reporter
    reporter.progress(0, 1, "writing")
    with all_or_none() as written:
        write_cast(output, state)
        write_displacement_picture(job, castable_files(output)[1])
        atomic_write(castable_files(output)[2], lambda temporary: temporary.write_text(json.dumps(report, indent=2)))
    verdict = "castable" if job.deformation.castable else "NOT castable (best result written)"
    reporter.say(f"{verdict}: energy {job.deformation.energy:.3g} at tau {state.tolerance}, {job.deformation.runs} runs, "
                 f"Hausdorff {job.relative_hausdorff:.4f} of the diagonal, volume {100 * job.volume_change:+.2f} %")
    for limitation in job.deformation.limitations:
        reporter.say(f"limitation: {limitation}")
    for path in written:
        reporter.say(str(path))
    reporter.result(report)
    return 0 if job.deformation.castable else EXIT_FAILURE
