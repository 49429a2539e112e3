"""The kernel's own error for geometry it could not build.

Bad input is a :class:`ValueError` (a :class:`kernel.core.parameters.ParameterError`)
raised before any work; a :class:`GeometryError` says that valid input led to a
shape the kernel could not make valid (an OCCT boolean, a mesh boolean, a
mold half that does not survive single precision). It lives here, away from
OCCT, so the mesh-only pipelines raise it without loading OpenCascade.
"""

from __future__ import annotations


class GeometryError(RuntimeError):
    """The kernel could not build a valid solid or mesh for a part."""
