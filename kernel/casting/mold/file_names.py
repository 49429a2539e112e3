"""The names of a mold's files: what :func:`kernel.casting.mold.output.write_mold` writes.

Apart from the writer (which loads trimesh and the mold builder) so that the
command line can check its output paths before any work, importing nothing
but the standard library.
"""

from __future__ import annotations

from pathlib import Path

MOLD_SUFFIXES = (".stl", ".3mf")
"""Formats of each half, in the order they are written."""


def mold_files(out_dir: Path, stem: str) -> list[Path]:
    """The files :func:`kernel.casting.mold.output.write_mold` writes into ``out_dir``, in the order it writes them."""
    out_dir = Path(out_dir)
    halves = [out_dir / f"{stem}_half_{half}{suffix}" for half in (1, 2) for suffix in MOLD_SUFFIXES]
    return [*halves, out_dir / f"{stem}_mold.png", out_dir / f"{stem}_mold.json"]
