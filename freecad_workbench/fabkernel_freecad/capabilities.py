"""Which Python packages each FabKernel command needs, and what to say when one is missing.

The Addon Manager installs only allow-listed packages (not build123d's range,
manifold3d or the extras' pytetwild, clarabel, adobe-lagrange), so a workbench
it installed may lack some. The workbench still loads: each command belongs to
a capability whose packages are checked, without importing them, when the
command is registered and run; a command whose packages are missing says which
and how to install them (:func:`missing_message`) instead of failing.
App side, free of the kernel's geometry: ``kernel.core.optional`` names the extras,
and the workbench's ``package.xml`` (kept equal to ``pyproject.toml`` by
``tests/cli/test_packaging.py``) gives each package's version bounds, which an
installed package must meet too (FreeCAD 1.1's Addon Manager pins build123d 0.11.1).
"""

from __future__ import annotations

import importlib.metadata
import importlib.util
import re
import sys
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from kernel.core.optional import EXTRAS

PACKAGE_XML = Path(__file__).resolve().parent.parent / "package.xml"
"""The workbench's own package metadata, which ships with it in every install."""
METADATA_NAMESPACE = "https://wiki.freecad.org/Package_Metadata"
"""The XML namespace of package.xml (FreeCAD's Package_Metadata format 1)."""
VERSION_OPERATORS = {"version_lt": "<", "version_lte": "<=", "version_eq": "==", "version_gte": ">=", "version_gt": ">"}
"""package.xml's version attributes of a <depend>, as pip's comparison operators."""
INSTALL_SCRIPT_HINT = "or run `bash scripts/install_freecad.sh` in a fabkernel checkout, which installs them all"
"""The other way in: the set-up script builds the kernel environment with every extra."""


@dataclass(frozen=True)
class Capability:
    """What a group of commands does and the top-level modules it imports.

    title : str
        The subject of the message, e.g. ``"Make castable"``.
    modules : tuple of str
        Top-level import names (``"lagrange"``, not ``"adobe-lagrange"``).
    """

    title: str
    modules: tuple[str, ...]


MESH_MODULES = ("numpy", "scipy", "trimesh", "numba")
"""What the castability analysis needs: all on the Addon Manager's allow-list."""
MOLD_MODULES = (*MESH_MODULES, "manifold3d", "build123d")
"""Molds are meshes, but kernel.brep.booleans (imported by kernel.mesh.manifold) imports build123d."""
CAPABILITIES = {
    "joints": Capability("print-in-place joints", ("build123d",)),
    "analysis": Capability("the castability analysis", MESH_MODULES),
    "mold": Capability("two-piece molds", MOLD_MODULES),
    "castable": Capability("making a shape castable", (*MOLD_MODULES, "pytetwild", "pyvista")),
    "ribs": Capability("rib reinforcement", (*MOLD_MODULES, "clarabel", "lagrange")),
}
"""Each capability and the modules its kernel code imports, at import time or when it runs
(``freecad_tests/test_missing_packages.py`` hides them and checks)."""


@dataclass(frozen=True)
class Command:
    """A FreeCAD command of the workbench: its menu text, capability and Gui module.

    ``gui_module`` is the module of :mod:`fabkernel_freecad` whose
    ``register_commands()`` registers it.
    """

    title: str
    capability: str
    gui_module: str


COMMANDS = {
    "FabKernel_Hinge": Command("Hinge", "joints", "joint_gui"),
    "FabKernel_BallSocket": Command("Ball and socket", "joints", "joint_gui"),
    "FabKernel_Slider": Command("Slider", "joints", "joint_gui"),
    "FabKernel_AttachHinge": Command("Attach hinge", "joints", "commands_gui"),
    "FabKernel_AttachBallSocket": Command("Attach ball and socket", "joints", "commands_gui"),
    "FabKernel_AttachSlider": Command("Attach slider", "joints", "commands_gui"),
    "FabKernel_SplitBodies": Command("Split bodies", "joints", "commands_gui"),
    "FabKernel_ExportForPrint": Command("Export for print", "joints", "commands_gui"),
    "FabKernel_AnalyzeCastability": Command("Analyze castability", "analysis", "castability_gui"),
    "FabKernel_TwoPieceMold": Command("Make two-piece mold", "mold", "mold_box_gui"),
    "FabKernel_MakeCastable": Command("Make castable", "castable", "castable_gui"),
    "FabKernel_ReinforceShell": Command("Reinforce shell", "ribs", "shell_ribs_gui"),
}
"""Every command of the workbench, in toolbar order."""


def is_installed(module: str) -> bool:
    """True if top-level ``module`` can be found, without importing it.

    A ``None`` in ``sys.modules`` (a module hidden on purpose) counts as missing.
    """
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):  # a finder refusing it; a module without a spec
        return False


def missing_modules(capability: str) -> tuple[str, ...]:
    """The modules of ``capability`` (a key of :data:`CAPABILITIES`) not installed or outside their bounds."""
    if capability not in CAPABILITIES:
        raise ValueError(f"capability = {capability!r}: must be one of {sorted(CAPABILITIES)}; add it to CAPABILITIES")
    return tuple(module for module in CAPABILITIES[capability].modules if module_problem(module) is not None)


def distribution_of(module: str) -> str:
    """The pip distribution that provides top-level ``module`` (``"lagrange"`` -> ``"adobe-lagrange"``)."""
    for extra in EXTRAS.values():
        if module in extra.modules:
            return extra.distributions[extra.modules.index(module)]
    return module


def extra_of(module: str) -> str | None:
    """The name of the fabkernel extra that brings ``module``, or None for the default install."""
    return next((name for name, extra in EXTRAS.items() if module in extra.modules), None)


@lru_cache(maxsize=1)
def python_bounds() -> dict[str, tuple[tuple[str, str], ...]]:
    """Each Python dependency of package.xml and its bounds, by distribution name.

    E.g. ``{"pytetwild": ((">=", "0.4.2"), ("<", "0.5")), ...}``, from the
    ``version_*`` attributes of its ``<depend type="python">`` elements.
    """
    root = ElementTree.parse(PACKAGE_XML).getroot()
    return {
        depend.text.strip(): tuple((VERSION_OPERATORS[key], value) for key, value in depend.attrib.items() if key in VERSION_OPERATORS)
        for depend in root.iter(f"{{{METADATA_NAMESPACE}}}depend")
        if depend.get("type") == "python"
    }


def python_requirements() -> dict[str, str]:
    """Each Python dependency of package.xml as a pip requirement (``"pytetwild>=0.4.2,<0.5"``), by name."""
    return {name: name + ",".join(operator + version for operator, version in bounds) for name, bounds in python_bounds().items()}


def release(version: str) -> tuple[int, ...]:
    """The numeric release of a version string: ``"0.13.0.dev1+g12"`` -> ``(0, 13, 0)``; ``()`` if none."""
    found = re.match(r"\d+(\.\d+)*", version.strip())
    return tuple(int(part) for part in found.group().split(".")) if found else ()


def _compare(left: tuple[int, ...], right: tuple[int, ...]) -> int:
    """-1, 0 or 1 as release ``left`` is below, equal to or above ``right`` (missing parts are zeros)."""
    width = max(len(left), len(right))
    left, right = left + (0,) * (width - len(left)), right + (0,) * (width - len(right))
    return (left > right) - (left < right)


COMPARISONS = {"<": (-1,), "<=": (-1, 0), "==": (0,), ">=": (0, 1), ">": (1,)}
"""Which outcomes of :func:`_compare` each operator accepts."""


def version_problem(distribution: str, version: str) -> str | None:
    """Why ``version`` of ``distribution`` is outside package.xml's bounds, or None if it is within them.

    Compares numeric releases only (pre-releases count as their release).
    """
    bounds = python_bounds().get(distribution, ())
    installed = release(version)
    if not installed or all(_compare(installed, release(bound)) in COMPARISONS[operator] for operator, bound in bounds):
        return None
    return f"{distribution} {version} is installed, outside {','.join(operator + bound for operator, bound in bounds)}"


def installed_version(distribution: str) -> str | None:
    """The installed version of ``distribution``, or None when its metadata can't be found."""
    try:
        return importlib.metadata.version(distribution)
    except importlib.metadata.PackageNotFoundError:
        return None


def module_problem(module: str) -> str | None:
    """Why top-level ``module`` can't be used: "not installed", a version outside the bounds, or None."""
    if not is_installed(module):
        return "not installed"
    version = installed_version(distribution_of(module))
    return None if version is None else version_problem(distribution_of(module), version)


def pip_line(modules: tuple[str, ...]) -> str:
    """``pip install 'name>=a,<b' ...`` for the distributions of ``modules``."""
    requirements = python_requirements()
    distributions = [distribution_of(module) for module in modules]
    return "pip install " + " ".join(f"'{requirements.get(name, name)}'" for name in distributions)


def install_advice(modules: tuple[str, ...]) -> str:
    """How to install ``modules`` into the Python FreeCAD runs: pip lines, the extra, the set-up script."""
    python = f"the Python FreeCAD runs (Python {sys.version_info.major}.{sys.version_info.minor})"
    extras = sorted({extra for extra in map(extra_of, modules) if extra})
    defaults = tuple(module for module in modules if extra_of(module) is None)
    parts = []
    if defaults:
        parts.append(f"{', '.join(defaults)} {'is' if len(defaults) == 1 else 'are'} part of fabkernel's default install")
    for extra in extras:
        members = " and ".join(EXTRAS[extra].distributions)
        parts.append(f"{members} come with fabkernel's {extra} extra (pip install 'fabkernel[{extra}]')")
    return f"{'; '.join(parts)}. Install into {python}: {pip_line(modules)}; {INSTALL_SCRIPT_HINT}"


def capability_message(capability: str, subject: str | None = None) -> str | None:
    """What a user reads when ``capability`` lacks packages, or None when all are installed.

    ``subject`` (default: the capability's title) starts the sentence.
    """
    missing = missing_modules(capability)
    if not missing:
        return None
    subject = subject or CAPABILITIES[capability].title
    absent = [distribution_of(module) for module in missing if not is_installed(module)]
    outdated = [problem for problem in map(module_problem, missing) if problem not in (None, "not installed")]
    clauses = [f"{_and(absent)}, which {'is' if len(absent) == 1 else 'are'} not installed"] if absent else []
    installed = [distribution_of(module) for module in missing if is_installed(module)]
    clauses += [f"another version of {_and(installed)} ({_and(outdated)})"] if outdated else []
    return f"{subject} needs {' and '.join(clauses)}. {install_advice(missing)}"


def _and(names: list[str]) -> str:
    """``["a", "b", "c"]`` -> ``"a, b and c"``."""
    return " and ".join(", ".join(names).rsplit(", ", 1))


def missing_message(command_name: str) -> str | None:
    """What command ``command_name`` says instead of running, or None when it can run."""
    if command_name not in COMMANDS:
        raise ValueError(f"command_name = {command_name!r}: must be one of {sorted(COMMANDS)}; add it to COMMANDS")
    command = COMMANDS[command_name]
    return capability_message(command.capability, command.title)


def unavailable_summary() -> list[str]:
    """One line per capability with missing packages, naming its commands; empty when all can run."""
    lines = []
    for name in CAPABILITIES:
        titles = [command.title for command in COMMANDS.values() if command.capability == name]
        message = capability_message(name, f"{CAPABILITIES[name].title} ({', '.join(titles)})")
        if message:
            lines.append(message)
    return lines
