"""OpenSCAD twins of the joints: find a template, fill in values, render.

``templates/<joint>.scad`` mirror :mod:`kernel.print_in_place.parameters` with the same
parameter names, defaults and formulas (Customizer style). A parameter line
of a template reads ``name = value; // comment``; instantiating a template
rewrites those lines, so the written ``.scad`` is self-contained. A Python
``None`` (a derived default) is written as OpenSCAD's ``undef``.
"""

from __future__ import annotations

import dataclasses
import re
import shutil
import subprocess
from collections.abc import Mapping
from pathlib import Path

from kernel.core.files import atomic_write

OPENSCAD_INSTALL_HINT = "install OpenSCAD (Debian: apt-get install openscad)"


class OpenScadError(RuntimeError):
    """openscad is missing or failed to render."""


def templates_dir() -> Path:
    """Folder of the ``.scad`` templates: ``templates/`` of a source checkout,
    or ``kernel/templates`` inside an installed wheel."""
    package = Path(__file__).resolve().parents[1]
    for candidate in (package.parent / "templates", package / "templates"):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f"no OpenSCAD templates beside {package}")


def template_path(joint_name: str) -> Path:
    """Path of ``templates/<joint_name>.scad``."""
    path = templates_dir() / f"{joint_name}.scad"
    if not path.is_file():
        raise FileNotFoundError(f"no OpenSCAD template for joint {joint_name!r} at {path}")
    return path


def scad_literal(value: object) -> str:
    """OpenSCAD source for a Python value: numbers, strings, booleans, None."""
    if value is None:
        return "undef"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (int, float)):
        return repr(value)
    raise TypeError(f"no OpenSCAD literal for {type(value).__name__} {value!r}")


def instantiate_template(template_text: str, values: Mapping[str, object]) -> str:
    """Template text with each ``name = ...;`` parameter line set to ``values[name]``.

    Raises
    ------
    KeyError
        A name in ``values`` has no parameter line in the template.
    """
    text = template_text
    for name, value in values.items():
        pattern = re.compile(rf"^{re.escape(name)}\s*=\s*[^;]*;", re.MULTILINE)
        text, count = pattern.subn(f"{name} = {scad_literal(value)};", text, count=1)
        if count == 0:
            raise KeyError(f"template has no parameter line for {name!r}")
    return text


def joint_scad(joint: object, joint_name: str) -> str:
    """Self-contained OpenSCAD source for a joint dataclass instance."""
    values = {field.name: getattr(joint, field.name) for field in dataclasses.fields(joint)}
    return instantiate_template(template_path(joint_name).read_text(), values)


def write_scad(path: Path, joint: object, joint_name: str) -> Path:
    """Write :func:`joint_scad` to ``path`` atomically."""
    source = joint_scad(joint, joint_name)
    return atomic_write(Path(path), lambda temporary: temporary.write_text(source))


def openscad_executable() -> str:
    """Path of the ``openscad`` binary, or :class:`OpenScadError` with the install hint."""
    found = shutil.which("openscad")
    if found is None:
        raise OpenScadError(f"openscad not found on PATH; {OPENSCAD_INSTALL_HINT}")
    return found


def render_stl(scad_file: Path, stl_file: Path, definitions: Mapping[str, object] | None = None, timeout: float = 600.0) -> Path:
    """Render ``scad_file`` to ``stl_file`` with the real openscad.

    Parameters
    ----------
    definitions : mapping, optional
        Extra ``-D name=value`` overrides.
    timeout : float, seconds, default 600

    Raises
    ------
    OpenScadError
        openscad is missing, exits non-zero, or writes nothing.
    """
    command = [openscad_executable(), "-o", str(stl_file), str(scad_file)]
    for name, value in (definitions or {}).items():
        command += ["-D", f"{name}={scad_literal(value)}"]
    completed = subprocess.run(command, capture_output=True, text=True, timeout=timeout, check=False)
    if completed.returncode != 0 or not Path(stl_file).is_file():
        raise OpenScadError(f"openscad failed on {scad_file} ({completed.returncode}): {completed.stderr.strip()[-2000:]}")
    return Path(stl_file)
