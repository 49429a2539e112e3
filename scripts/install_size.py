"""Print the size of fabkernel's default install and of what each extra adds.

Run it with the environment's Python: ``.venv/bin/python scripts/install_size.py``.
It needs no network: it reads the requirements from this checkout's
``pyproject.toml``, follows them through the installed distributions'
metadata (their ``Requires-Dist``, with markers and extras) to the dependency
closure, and sums the files each distribution's RECORD lists, as installed.
So the figures are exact for the versions in this environment (site-packages
only; Python itself is not counted). An extra's row is what it adds to the
default install; shared dependencies are counted once in the last row.
"""

from __future__ import annotations

import argparse
import importlib.metadata as metadata
import platform
import sys
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

try:
    from packaging.requirements import Requirement
    from packaging.utils import canonicalize_name
except ImportError:  # an environment without packaging still has pip's copy
    from pip._vendor.packaging.requirements import Requirement
    from pip._vendor.packaging.utils import canonicalize_name

ROOT = Path(__file__).resolve().parents[1]
MIB = 2**20
"""Bytes in a mebibyte: the table's unit."""
OWN_FOLDERS = ("kernel", "templates")
"""What fabkernel's own wheel holds, measured in the checkout (an editable install records none of it)."""


@dataclass
class Closure:
    """Distributions reached from a set of requirements.

    installed : dict, canonical name -> bytes on disk
    missing : set of str, required but not installed here (their sizes are unknown)
    """

    installed: dict[str, int] = field(default_factory=dict)
    missing: set[str] = field(default_factory=set)

    def size(self, names=None) -> int:
        """Bytes of ``names`` (default: all installed)."""
        return sum(self.installed[name] for name in (self.installed if names is None else names))


def distribution_size(distribution: metadata.Distribution) -> int:
    """Bytes of the files a distribution's RECORD lists that exist on disk."""
    total = 0
    for record in distribution.files or ():
        path = Path(distribution.locate_file(record))
        if path.is_file():
            total += path.stat().st_size
    return total


def own_size(root: Path = ROOT) -> int:
    """Bytes of fabkernel's own package files in the checkout (no caches)."""
    files = (path for folder in OWN_FOLDERS for path in (root / folder).rglob("*"))
    return sum(path.stat().st_size for path in files if path.is_file() and "__pycache__" not in path.parts)


def project_table(root: Path = ROOT) -> dict:
    """The ``[project]`` table of the checkout's pyproject.toml."""
    return tomllib.loads((root / "pyproject.toml").read_text())["project"]


def requirements_of(project: dict, extras: tuple[str, ...]) -> list[Requirement]:
    """The requirements of the default install plus ``extras``, self-references expanded."""
    name = canonicalize_name(project["name"])
    pending = list(project["dependencies"]) + [text for extra in extras for text in project["optional-dependencies"][extra]]
    requirements, expanded = [], set()
    while pending:
        requirement = Requirement(pending.pop())
        if canonicalize_name(requirement.name) != name:
            requirements.append(requirement)
            continue
        for extra in sorted(set(requirement.extras) - expanded):  # e.g. all = ["fabkernel[deform,ribs]"]
            expanded.add(extra)
            pending.extend(project["optional-dependencies"][extra])
    return requirements


def closure(requirements: list[Requirement]) -> Closure:
    """Follow ``requirements`` through the installed distributions' metadata."""
    result = Closure()
    done: set[tuple[str, str]] = set()
    pending = [(requirement, "") for requirement in requirements]
    while pending:
        requirement, parent_extra = pending.pop()
        if requirement.marker is not None and not requirement.marker.evaluate({"extra": parent_extra}):
            continue
        name = canonicalize_name(requirement.name)
        try:
            distribution = metadata.distribution(name)
        except metadata.PackageNotFoundError:
            result.missing.add(name)
            continue
        if name not in result.installed:
            result.installed[name] = distribution_size(distribution)
        for extra in ("", *sorted(requirement.extras)):
            if (name, extra) in done:
                continue
            done.add((name, extra))
            pending.extend((Requirement(text), extra) for text in distribution.requires or ())
    return result


def largest(closure_: Closure, names, count: int) -> str:
    """The ``count`` largest of ``names`` as 'name MiB, ...'."""
    ranked = sorted(names, key=lambda name: -closure_.installed[name])[:count]
    return ", ".join(f"{name} {closure_.installed[name] / MIB:.0f}" for name in ranked)


def _only_self_references(project: dict, extra: str) -> bool:
    """True for an extra made only of other extras (``all = ["fabkernel[deform,ribs]"]``)."""
    name = canonicalize_name(project["name"])
    return all(canonicalize_name(Requirement(text).name) == name for text in project["optional-dependencies"][extra])


def size_rows(project: dict, count: int) -> list[tuple[str, str, str, str]]:
    """Rows (set, packages, MiB, largest) of the table."""
    default = closure(requirements_of(project, ()))
    own = own_size()
    rows = [("default: pip install fabkernel", str(len(default.installed) + 1), f"{(default.size() + own) / MIB:.0f}",
             largest(default, default.installed, count))]
    extras = list(project["optional-dependencies"])
    for extra in extras:
        reached = closure(requirements_of(project, (extra,)))
        added = set(reached.installed) - set(default.installed)
        if reached.missing - default.missing:
            rows.append((f"+ {extra}", "-", "-", f"not installed here (missing: {', '.join(sorted(reached.missing))})"))
            continue
        rows.append((f"+ {extra}", str(len(added)), f"{reached.size(added) / MIB:.0f}", largest(reached, added, count)))
    installed_extras = tuple(extra for extra, row in zip(extras, rows[1:]) if row[1] != "-")
    everything = closure(requirements_of(project, installed_extras))
    named = [extra for extra in installed_extras if not _only_self_references(project, extra)]  # not "all"
    rows.append((f"everything: default + {' + '.join(named)}", str(len(everything.installed) + 1),
                 f"{(everything.size() + own) / MIB:.0f}", largest(everything, everything.installed, count)))
    return rows


def format_table(rows) -> str:
    """Rows as aligned columns under a header."""
    header = ("install", "packages", "MiB", "largest (MiB)")
    widths = [max(len(row[column]) for row in (header, *rows)) for column in range(3)]
    lines = []
    for row in (header, *rows):
        lines.append(f"{row[0]:<{widths[0]}}  {row[1]:>{widths[1]}}  {row[2]:>{widths[2]}}  {row[3]}")
    return "\n".join(lines)


def main(argv=None) -> int:
    """Print the table; return the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--largest", type=int, default=3, help="how many of the largest packages to name per row (default 3)")
    arguments = parser.parse_args(argv)
    if arguments.largest < 0:
        parser.error(f"--largest = {arguments.largest}: must be >= 0")
    project = project_table()
    print(f"fabkernel {project['version']}: installed sizes in {sys.prefix} "
          f"(Python {platform.python_version()}, {platform.system()} {platform.machine()}; site-packages only)")
    print(format_table(size_rows(project, arguments.largest)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
