"""Optional dependencies: imported at first use, or an ImportError that names the extra.

The default install carries what joints, molds and the castability analysis
need. Two capabilities need heavy packages, so they are extras of
``pyproject.toml``: ``deform`` (fTetWild through pytetwild, which imports
pyvista and so VTK, about 630 MiB) for tetrahedral meshes, and ``ribs``
(Clarabel's cone solver and adobe-lagrange's direction fields) for the rib
layout. Kernel modules import them only through :func:`import_optional`,
inside the function that needs them, so ``import kernel`` and the command
line start without them, and a missing one says which extra to install
(house style rule 3, as trimesh does).
"""

from __future__ import annotations

import importlib
import importlib.util
from dataclasses import dataclass
from types import ModuleType


@dataclass(frozen=True)
class Extra:
    """One optional-dependency group of ``pyproject.toml``.

    name : str
        The extra, as in ``pip install 'fabkernel[name]'``.
    capability : str
        What needs it, the subject of the error message.
    distributions : tuple of str
        Its pip distributions (names without version bounds).
    modules : tuple of str
        The top-level modules those distributions provide.
    """

    name: str
    capability: str
    distributions: tuple[str, ...]
    modules: tuple[str, ...]


EXTRAS = {
    "deform": Extra(
        "deform",
        "tetrahedral meshing (fabkernel castable and mold --deform; the solid FEA check)",
        ("pytetwild", "pyvista"),
        ("pytetwild", "pyvista"),
    ),
    "ribs": Extra(
        "ribs",
        "the rib layout (fabkernel ribs)",
        ("clarabel", "adobe-lagrange"),
        ("clarabel", "lagrange"),
    ),
}
"""The extras whose packages the kernel imports lazily, by extra name; a test
checks them against ``pyproject.toml``'s optional dependencies."""


TBB_ADVICE = (
    "an older Intel TBB was loaded first (the system's, through numba's parallel loops or FreeCAD's OCCT); "
    "call kernel.core.tbb_order.prefer_bundled_tbb() before anything loads TBB, as the kernel's parallel modules do"
)
"""What to do when an optional binary fails on a missing TBB symbol (see :mod:`kernel.core.tbb_order`)."""


class MissingExtraError(ModuleNotFoundError):
    """An optional package is not installed; the message names its extra and the pip command.

    ``extra`` is the extra's name, ``name`` (as for any ModuleNotFoundError)
    the module that is missing.
    """

    def __init__(self, message: str, *, extra: str, name: str) -> None:
        super().__init__(message, name=name)
        self.extra = extra


def extra_of(module: str) -> Extra:
    """The extra that provides top-level ``module``, or ValueError."""
    for extra in EXTRAS.values():
        if module in extra.modules:
            return extra
    known = sorted(name for extra in EXTRAS.values() for name in extra.modules)
    raise ValueError(f"module = {module!r}: must be one of the optional modules {known}; add it to kernel.core.optional.EXTRAS")


def install_message(extra: Extra, missing: str) -> str:
    """What a user reads when ``missing`` (a module of ``extra``) is not installed."""
    return (
        f"{extra.capability} needs {missing}, which comes with the {extra.name} extra: "
        f"pip install 'fabkernel[{extra.name}]' (or pip install {' '.join(extra.distributions)})"
    )


def import_optional(module: str) -> ModuleType:
    """Import the optional top-level ``module`` (e.g. ``"clarabel"``) and return it.

    Raises
    ------
    MissingExtraError
        ``module``, or a module it imports, is not installed: the message
        names the extra and the pip command that installs it.
    ImportError
        It is installed but fails to load (a broken or clashing binary): the
        message keeps the loader's reason and says how to reinstall.
    ValueError
        ``module`` is not one of :data:`EXTRAS`' modules.
    """
    extra = extra_of(module)
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as err:
        missing = (err.name or module).partition(".")[0]
        raise MissingExtraError(install_message(extra, missing), extra=extra.name, name=missing) from err
    except ImportError as err:
        advice = TBB_ADVICE if "tbb" in str(err).lower() else f"reinstall it: pip install --force-reinstall 'fabkernel[{extra.name}]'"
        raise ImportError(
            f"{extra.capability} needs {module}, from the {extra.name} extra, which is installed but "
            f"can't be loaded ({err}); {advice}",
            name=module,
        ) from err


def require_extra(name: str) -> None:
    """Check, without importing anything, that every module of extra ``name`` is installed.

    For a command to refuse up front, before any work, what it would fail
    on later (e.g. ``require_extra("ribs")`` at the start of ``ribs``).

    Raises
    ------
    MissingExtraError
        A module of the extra is not installed (or is hidden by a ``None``
        in ``sys.modules``).
    ValueError
        ``name`` is not one of :data:`EXTRAS`.
    """
    if name not in EXTRAS:
        raise ValueError(f"extra = {name!r}: must be one of {sorted(EXTRAS)}; add it to kernel.core.optional.EXTRAS")
    extra = EXTRAS[name]
    for module in extra.modules:
        if importlib.util.find_spec(module) is None:
            raise MissingExtraError(install_message(extra, module), extra=name, name=module)
