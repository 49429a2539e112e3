"""Writing named bodies to STEP, BREP and STL, and reading STEP bodies back.

STEP keeps each body as a named solid; BREP holds their compound; STL holds
all bodies in one file, or one file per body. Every writer goes through
:func:`kernel.core.files.atomic_write`, so a failure leaves no partial file.
build123d is imported inside the writers, so the suffix tables import light.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

from kernel.core.files import atomic_write

if TYPE_CHECKING:  # build123d (OCP) is imported by the writers that need it
    import build123d as bd

STEP_SUFFIXES = (".step", ".stp")
BREP_SUFFIXES = (".brep",)
STL_SUFFIXES = (".stl",)
EXPORT_SUFFIXES = STEP_SUFFIXES + BREP_SUFFIXES + STL_SUFFIXES


def named_compound(bodies: Mapping[str, bd.Shape], label: str) -> bd.Compound:
    """Compound of ``bodies`` whose children carry the dict keys as labels."""
    import build123d as bd
    children = []
    for name, body in bodies.items():
        child = body.moved(bd.Location())
        child.label = name
        children.append(child)
    compound = bd.Compound(children=children)
    compound.label = label
    return compound


def write_step(path: Path, bodies: Mapping[str, bd.Shape], label: str) -> Path:
    """One STEP file holding each body as a named solid (mm)."""
    import build123d as bd

    compound = named_compound(bodies, label)
    return atomic_write(path, lambda temporary: bd.export_step(compound, temporary))


def write_brep(path: Path, bodies: Mapping[str, bd.Shape], label: str) -> Path:
    """One OCCT BREP file holding the compound of the bodies."""
    import build123d as bd

    compound = named_compound(bodies, label)
    return atomic_write(path, lambda temporary: bd.export_brep(compound, temporary))


def write_stl(path: Path, bodies: Mapping[str, bd.Shape]) -> Path:
    """One binary STL holding all bodies, ready to print in place."""
    import build123d as bd

    compound = bd.Compound(children=[body.moved(bd.Location()) for body in bodies.values()])
    return atomic_write(path, lambda temporary: _export_stl(compound, temporary))


def write_stl_per_body(path: Path, bodies: Mapping[str, bd.Shape]) -> list[Path]:
    """One binary STL per body, named ``<stem>_<body><suffix>`` beside ``path``."""
    path = Path(path)
    return [
        atomic_write(path.with_name(f"{path.stem}_{name}{path.suffix}"), lambda temporary, body=body: _export_stl(body, temporary))
        for name, body in bodies.items()
    ]


def _export_stl(shape: bd.Shape, path: Path) -> None:
    from kernel.brep.tessellate import solid_to_mesh

    solid_to_mesh(shape).export(path, file_type="stl")


def write_bodies(path: Path, bodies: Mapping[str, bd.Shape], label: str, split_stl: bool = False) -> list[Path]:
    """Write ``bodies`` in the format of ``path``'s suffix; return the files written.

    Parameters
    ----------
    path : Path
        Target; its suffix picks the format (``.step``/``.stp``, ``.brep``, ``.stl``).
    bodies : mapping of str to build123d.Shape
        Bodies by name, e.g. ``{"A": part_a, "B": part_b}``.
    label : str
        Name of the assembly in STEP and BREP.
    split_stl : bool, default False
        For STL, one file per body instead of one file with all.

    Raises
    ------
    ValueError
        ``bodies`` is empty, or the suffix is not one of :data:`EXPORT_SUFFIXES`.
    kernel.core.files.ExportError
        Writing failed; nothing was left at the target.
    """
    path = Path(path)
    if not bodies:
        raise ValueError(f"bodies = {{}}: nothing to write to {path.name}; pass at least one named body")
    suffix = path.suffix.lower()
    if suffix in STEP_SUFFIXES:
        return [write_step(path, bodies, label)]
    if suffix in BREP_SUFFIXES:
        return [write_brep(path, bodies, label)]
    if suffix in STL_SUFFIXES:
        return write_stl_per_body(path, bodies) if split_stl else [write_stl(path, bodies)]
    raise ValueError(f"output {path.name}: unknown format {suffix!r}; use one of {', '.join(EXPORT_SUFFIXES)}")


def read_step_bodies(path: Path) -> dict[str, bd.Solid]:
    """Solids of a STEP file by label (``"1"``, ``"2"``, ... where unlabelled)."""
    import build123d as bd

    labelled = _labelled_solids(bd.import_step(Path(path)))
    return {label or str(index + 1): solid for index, (label, solid) in enumerate(labelled)}


def _labelled_solids(shape: bd.Shape) -> list[tuple[str, bd.Solid]]:
    """(label, solid) for every solid in the assembly tree under ``shape``."""
    import build123d as bd

    if isinstance(shape, bd.Solid):
        return [(shape.label, shape)]
    if shape.children:
        return [pair for child in shape.children for pair in _labelled_solids(child)]
    return [("", solid) for solid in shape.solids()]
