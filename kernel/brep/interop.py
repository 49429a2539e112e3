"""Handing kernel solids to CadQuery.

build123d and CadQuery both wrap OCCT's ``TopoDS_Shape`` through OCP, so a
solid crosses without copying when both import the same OCP build. That is
the pair pinned by the ``cadquery`` extra: build123d 0.12 with CadQuery 2.8
on OCP 7.9.3 (CadQuery next to build123d 0.13 breaks ``import build123d``).
"""

from __future__ import annotations

import build123d as bd

CADQUERY_INSTALL_HINT = (
    "CadQuery interop needs the cadquery extra in its own environment: "
    "pip install 'fabkernel[cadquery]' (build123d 0.12 with CadQuery 2.8)"
)


def to_cadquery(shape: bd.Shape):
    """Return ``shape`` as a ``cadquery.Shape`` (a ``cq.Solid`` for a solid).

    Raises
    ------
    ImportError
        CadQuery is not installed, with the command that installs it.
    TypeError
        ``shape`` is not a build123d shape.
    """
    if not isinstance(shape, bd.Shape) or shape.wrapped is None:
        raise TypeError(f"to_cadquery expects a non-empty build123d shape, got {type(shape).__name__}")
    try:
        import cadquery
    except ImportError as err:
        raise ImportError(CADQUERY_INSTALL_HINT) from err
    return cadquery.Shape.cast(shape.wrapped)
