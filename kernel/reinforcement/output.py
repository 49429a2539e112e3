"""Writing a rib reinforcement: its solids (STEP, STL, 3MF), pictures and JSON report.

Shared by ``fabkernel ribs`` and ``fabkernel demo``: the B-rep solid
(:mod:`kernel.reinforcement.brep`) goes to STEP, the mesh solid (:mod:`kernel.reinforcement.mesh`)
to STL and 3MF, each built once however many files ask for it; the pictures
of :mod:`kernel.reinforcement.pictures` and the report go next to the first file.
"""

from __future__ import annotations

import json
from pathlib import Path

import trimesh

from kernel.core.files import all_or_none, atomic_write
from kernel.reinforcement.brep import rib_solid_brep, write_step
from kernel.reinforcement.mesh import rib_solid_mesh
from kernel.reinforcement.placement import rib_placement
from kernel.reinforcement.pictures import write_design_plots
from kernel.reinforcement.settings import PRINTABLE_WALL

PICTURE_NAMES = ("design", "volume", "field")
"""The pictures of :func:`kernel.reinforcement.pictures.write_design_plots`, as ``<first stem>_<name>.png``."""


def reinforcement_files(outputs: list[Path]) -> list[Path]:
    """Every file :func:`write_reinforcement` writes for ``outputs``: the solids, pictures and report."""
    stem = Path(outputs[0]).with_suffix("")
    pictures = [stem.parent / f"{stem.name}_{name}.png" for name in PICTURE_NAMES]
    return [*map(Path, outputs), *pictures, stem.parent / f"{stem.name}_report.json"]


def write_reinforcement(result, outputs: list[Path | str], min_feature: float = PRINTABLE_WALL,
                        placement: str = "auto") -> tuple[list[Path], dict]:
    """Write the solids ``outputs`` name (by suffix), the pictures and ``<first stem>_report.json``.

    Parameters
    ----------
    result : kernel.reinforcement.pipeline.Reinforcement
    outputs : list of Path or str
        ``.step``/``.stp``, ``.stl`` or ``.3mf`` files; their folders must exist.
    min_feature : float, mm, default :data:`kernel.reinforcement.settings.PRINTABLE_WALL` (0.4)
        Smallest wall of the solids (:func:`kernel.reinforcement.streams.rib_streams`); 0 writes the design as optimized.
    placement : str, default "auto"
        Where the ribs sit across the shell (:func:`kernel.reinforcement.placement.rib_placement`).

    Returns
    -------
    The paths written (:func:`reinforcement_files`), and the report (also
    written). A failure or interrupt leaves none of the files.
    """
    outputs = [Path(path) for path in outputs]
    problem = result.problem
    placement = rib_placement(result.design, problem.shell_thickness, placement)
    options = dict(min_feature=min_feature, placement=placement)
    solids = {}
    with all_or_none() as written:
        for path in outputs:
            if path.suffix.lower() in (".step", ".stp"):
                solids.setdefault("brep", rib_solid_brep(problem, result.network, result.design, **options))
                write_step(solids["brep"], path)
            else:
                solids.setdefault("mesh", rib_solid_mesh(problem, result.network, result.design, **options))
                _write_mesh(solids["mesh"], path)
        stem = outputs[0].with_suffix("")
        write_design_plots(stem.parent, stem.name, result.design, result.cross_field, (problem.vertices, problem.faces))
        report = ribs_report(result, solids) | {"placement": placement, "min_feature_mm": min_feature}
        report_path = stem.parent / f"{stem.name}_report.json"
        atomic_write(report_path, lambda temporary: temporary.write_text(json.dumps(report, indent=2)))
    return list(written), report


def _write_mesh(mesh, path: Path) -> Path:
    """Write a :class:`kernel.reinforcement.mesh.RibMesh` as STL or 3MF, atomically."""
    solid = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
    return atomic_write(path, lambda temporary: solid.export(temporary, file_type=path.suffix.lower()[1:]))


def ribs_report(result, solids: dict | None = None) -> dict:
    """The JSON report of a :class:`kernel.reinforcement.pipeline.Reinforcement` and the solids built from it."""
    design, network, problem = result.design, result.network, result.problem
    report = {
        "triangles": len(problem.faces),
        "shell_thickness_mm": problem.shell_thickness,
        "max_thickness_mm": problem.max_thickness,
        "min_thickness_mm": problem.min_thickness,
        "cell_size_mm": problem.cell_size,
        "youngs_modulus_mpa": problem.material.youngs_modulus,
        "allowed_stress_mpa": problem.material.allowed_stress,
        "rib_volume_mm3": design.volume,
        "shell_volume_mm3": problem.shell_thickness * float(design.beams.area.sum()),
        "largest_stress_over_allowed": design.max_stress_ratio,
        "overloaded_blocks": design.overloaded,
        "volume_per_iteration_mm3": design.volume_history.tolist(),
        "network": {"cells": len(network.cell_sizes), "triangles": len(network.triangles),
                    "streams": len(network.streams)},
        "salient_faces": int(result.cross_field.salient.sum()),
        "seconds": result.seconds,
    }
    for kind, solid in (solids or {}).items():
        report[f"{kind}_volume_mm3"] = float(solid.volume)
    if solids:
        solid = solids.get("mesh", solids.get("brep"))
        report["added_by_min_feature_mm3"] = float(solid.volume) - report["shell_volume_mm3"] - design.volume
    return report
