"""The layers hold: mesh-only packages load no B-rep library, and nothing inside imports a façade.

The core, mesh, pictures and casting packages must import neither OCP nor
build123d (importing them costs seconds and the mesh-only mold pipeline never
needs OpenCascade): each of their modules is imported in an interpreter where
no other module of ``kernel`` was imported before it. The interpreter is one
fresh subprocess that imports the third-party libraries once and forks a child
per module, so the check stays fast. The import rules between packages are
read from the sources with ``ast``.
"""

from __future__ import annotations

import ast
import json
import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
KERNEL = ROOT / "kernel"

MESH_ONLY_PACKAGES = ("core", "mesh", "pictures", "casting")
"""Packages under kernel/ whose modules must not load a B-rep library."""

HEAVY = ("OCP", "build123d")
"""B-rep libraries (OpenCascade and its Python layer) the mesh-only packages must not load."""

FACADES = ("kernel.joints", "kernel.mold_box", "kernel.shell_ribs")
"""The capabilities' façades: clients (the CLI, the workbench) import them, internal modules never."""

LOWER_LAYERS = ("mesh", "pictures")
"""Packages below the capabilities and the B-rep layer."""

HIGHER_PACKAGES = ("kernel.casting", "kernel.reinforcement", "kernel.print_in_place", "kernel.brep")
"""What the lower layers must not import."""

_CHECKER = """
import importlib, json, os, sys
import numba, numpy, scipy.optimize, scipy.sparse, scipy.sparse.csgraph, scipy.sparse.linalg, scipy.spatial, trimesh
heavy = json.loads(sys.argv[1])
results = {}
for name in json.loads(sys.argv[2]):
    read, write = os.pipe()
    child = os.fork()
    if child == 0:
        os.close(read)
        try:
            importlib.import_module(name)
            answer = {"loaded": [module for module in heavy if module in sys.modules]}
        except BaseException as err:
            answer = {"error": f"{type(err).__name__}: {err}"}
        os.write(write, json.dumps(answer).encode())
        os._exit(0)
    os.close(write)
    with os.fdopen(read) as pipe:
        text = pipe.read()
    os.waitpid(child, 0)
    results[name] = json.loads(text) if text else {"error": "the child ended without an answer"}
print(json.dumps(results))
"""
"""Run by a fresh interpreter: third-party libraries once (none of them loads OCP), then one
forked child per module, in which nothing of ``kernel`` was imported before that module."""


def _modules(package: str) -> list[str]:
    """``kernel.<package>`` and every module under it, found on disk (nothing imported)."""
    names = [f"kernel.{package}"]
    for info in pkgutil.walk_packages([str(KERNEL / package)], f"kernel.{package}."):
        names.append(info.name)
    return sorted(names)


def _source_files(package: str | None = None) -> list[Path]:
    """The Python files of ``kernel/<package>/``, or of every package under kernel/."""
    folders = [KERNEL / package] if package else [path for path in KERNEL.iterdir() if (path / "__init__.py").is_file()]
    return sorted(path for folder in folders for path in folder.rglob("*.py"))


def _imported(path: Path) -> set[str]:
    """Every module a source file imports, at any depth (``from a import b`` counts a and a.b)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
            found.update(f"{node.module}.{alias.name}" for alias in node.names)
    return found


def _within(name: str, packages: tuple[str, ...]) -> bool:
    return any(name == package or name.startswith(package + ".") for package in packages)


@pytest.fixture(scope="module")
def loaded() -> dict[str, dict]:
    """For every module of the mesh-only packages, the B-rep libraries importing it loaded (or its error)."""
    names = [name for package in MESH_ONLY_PACKAGES for name in _modules(package)]
    run = subprocess.run([sys.executable, "-c", _CHECKER, json.dumps(HEAVY), json.dumps(names)],
                         cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("name", [name for package in MESH_ONLY_PACKAGES for name in _modules(package)])
def test_mesh_only_modules_import_no_brep_library(loaded, name):
    assert "error" not in loaded[name], loaded[name]
    assert loaded[name]["loaded"] == [], f"importing {name} loads {loaded[name]['loaded']}; see `python -X importtime -c 'import {name}'`"


def test_import_kernel_alone_loads_no_brep_library():
    code = f"import json, sys, kernel; print(json.dumps([name for name in {list(HEAVY)!r} if name in sys.modules]))"
    run = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert json.loads(run.stdout) == []


def test_the_walk_finds_the_packages_modules():
    assert {"kernel.core.errors", "kernel.mesh.primitives", "kernel.pictures.render",
            "kernel.casting.analysis.exact.candidates"} <= {name for package in MESH_ONLY_PACKAGES for name in _modules(package)}


@pytest.mark.parametrize("path", [path for path in _source_files() if "cli" not in path.relative_to(KERNEL).parts[:1]],
                         ids=lambda path: str(path.relative_to(ROOT)))
def test_internal_modules_import_no_facade(path):
    facades = sorted(name for name in _imported(path) if _within(name, FACADES))
    assert facades == [], f"{path.relative_to(ROOT)} imports the façade(s) {facades}; import the internal module instead"


@pytest.mark.parametrize("path", [path for package in LOWER_LAYERS for path in _source_files(package)],
                         ids=lambda path: str(path.relative_to(ROOT)))
def test_mesh_and_pictures_import_nothing_from_higher_packages(path):
    higher = sorted(name for name in _imported(path) if _within(name, HIGHER_PACKAGES))
    assert higher == [], f"{path.relative_to(ROOT)} imports {higher}: move what it needs into kernel.mesh or kernel.pictures"
