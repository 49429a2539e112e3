"""Optional extras and import hygiene: the kernel imports without the extras, a
missing one is named with its pip command (in Python and on the command line),
``import kernel`` has no side effects, and adobe-lagrange's TBB is loaded early
enough that the rib cross-field imports after numba's parallel loops ran.

Each process-wide check runs in a fresh interpreter, so what this test process
has imported already can't hide a side effect.
"""

from __future__ import annotations

import importlib.metadata
import importlib.util
import json
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
import trimesh
from packaging.requirements import Requirement

from kernel.core.optional import EXTRAS, MissingExtraError, import_optional, require_extra

ROOT = Path(__file__).resolve().parents[2]
OPTIONAL_MODULES = [module for extra in EXTRAS.values() for module in extra.modules]
HEAVY_MODULES = [*OPTIONAL_MODULES, "vtk", "matplotlib"]
"""Modules no kernel module may import at import time (vtk: what pyvista brings;
matplotlib: only the pictures need it, once they are drawn)."""


def _run_python(code: str, timeout: float = 600) -> subprocess.CompletedProcess:
    """Run ``code`` in a fresh interpreter of this environment, from the checkout."""
    return subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=timeout)


def _hide(modules) -> str:
    """Code that makes ``import m`` fail with ModuleNotFoundError, as if m were not installed."""
    return "import sys\n" + "".join(f"sys.modules[{module!r}] = None\n" for module in modules)


def _project() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]


def _names(requirements) -> list[str]:
    return [Requirement(text).name for text in requirements]


def test_the_extras_table_matches_pyproject():
    optional = _project()["optional-dependencies"]
    for name, extra in EXTRAS.items():
        assert _names(optional[name]) == list(extra.distributions)
    assert optional["all"] == [f"fabkernel[{','.join(sorted(EXTRAS))}]"]
    default = set(_names(_project()["dependencies"]))
    assert default.isdisjoint(name for extra in EXTRAS.values() for name in extra.distributions)


@pytest.mark.parametrize("extra", EXTRAS.values(), ids=list(EXTRAS))
def test_each_optional_module_comes_from_its_extras_distributions(extra):
    providers = importlib.metadata.packages_distributions()
    installed = [module for module in extra.modules if module in providers]
    if not installed:
        pytest.skip(f"the {extra.name} extra is not installed here")
    for module in installed:
        assert {name.lower() for name in providers[module]} & set(extra.distributions), module


@pytest.mark.parametrize("module", OPTIONAL_MODULES)
def test_a_hidden_module_is_named_with_its_extra_and_pip_command(monkeypatch, module):
    monkeypatch.setitem(sys.modules, module, None)
    extra = next(extra for extra in EXTRAS.values() if module in extra.modules)
    for attempt in (lambda: import_optional(module), lambda: require_extra(extra.name)):
        with pytest.raises(MissingExtraError) as raised:
            attempt()
        message = str(raised.value)
        assert f"needs {module}" in message
        assert f"pip install 'fabkernel[{extra.name}]'" in message
        assert f"pip install {' '.join(extra.distributions)}" in message
        assert raised.value.extra == extra.name and raised.value.name == module
        assert isinstance(raised.value, ImportError)


def test_a_module_missing_below_an_optional_one_names_the_extra_too():
    """pytetwild imports pyvista unconditionally: without pyvista, pytetwild's import fails."""
    if importlib.util.find_spec("pytetwild") is None:
        pytest.skip("the deform extra is not installed here")
    code = _hide(["pyvista"]) + (
        "from kernel.core.optional import import_optional, MissingExtraError\n"
        "try:\n    import_optional('pytetwild')\n"
        "except MissingExtraError as err:\n    print(err.extra, err.name, err, sep='|')\n"
    )
    extra, name, message = _run_python(code).stdout.strip().split("|")
    assert (extra, name) == ("deform", "pyvista")
    assert "pip install 'fabkernel[deform]'" in message


def test_unknown_modules_and_extras_are_refused_by_name():
    with pytest.raises(ValueError, match="module = 'numpy': must be one of the optional modules"):
        import_optional("numpy")
    with pytest.raises(ValueError, match="extra = 'fea': must be one of"):
        require_extra("fea")


def test_the_capabilities_raise_the_missing_extra(monkeypatch):
    """The kernel's own entry points, not just the helper, name the extra."""
    from kernel.mesh.tetrahedra import tetrahedralize
    from kernel.reinforcement.cross_field import complete_cross_field, optimize_strain_field

    sphere = trimesh.creation.icosphere(subdivisions=1)
    vertices, faces = np.asarray(sphere.vertices), np.asarray(sphere.faces)
    cases = [
        ("pytetwild", "deform", lambda: tetrahedralize(vertices, faces)),
        ("clarabel", "ribs", lambda: optimize_strain_field(vertices, faces, [0, 1, 2], np.ones((len(vertices), 3)), 0.5)),
        ("lagrange", "ribs", lambda: complete_cross_field(vertices, faces, np.zeros((len(faces), 3)), np.zeros(len(faces), bool))),
    ]
    for module, extra, call in cases:
        with monkeypatch.context() as hidden:
            hidden.setitem(sys.modules, module, None)
            with pytest.raises(MissingExtraError, match=rf"pip install 'fabkernel\[{extra}\]'"):
                call()


def test_every_kernel_module_imports_without_the_extras_and_loads_none():
    """The command line and every module start with the extras hidden; none is imported eagerly."""
    code = _hide(OPTIONAL_MODULES) + (
        "import importlib, json, pkgutil, kernel\n"
        "names = [m.name for m in pkgutil.walk_packages(kernel.__path__, 'kernel.') if not m.name.endswith('__main__')]\n"
        "for name in names:\n    importlib.import_module(name)\n"
        f"loaded = [m for m in {HEAVY_MODULES!r} if sys.modules.get(m) is not None]\n"
        "print(json.dumps({'names': names, 'loaded': loaded}))\n"
    )
    run = _run_python(code)
    assert run.returncode == 0, run.stderr
    report = json.loads(run.stdout.strip().splitlines()[-1])
    assert {"kernel.cli.app", "kernel.cli.ribs", "kernel.mesh.tetrahedra", "kernel.reinforcement.cross_field",
            "kernel.reinforcement.pipeline", "kernel.casting.deformation.job"} <= set(report["names"])
    assert report["loaded"] == []


def test_import_kernel_loads_nothing_and_exports_only_its_version():
    code = (
        "import json, sys\nbefore = set(sys.modules)\nimport kernel\n"
        "maps = open('/proc/self/maps').read()\n"
        "print(json.dumps({'public': [n for n in vars(kernel) if not n.startswith('_')],"
        " 'version': kernel.__version__, 'tbb': 'libtbb' in maps,"
        " 'new': sorted(set(sys.modules) - before)}))\n"
    )
    run = _run_python(code)
    assert run.returncode == 0, run.stderr
    report = json.loads(run.stdout)
    assert report["public"] == []
    assert report["version"] == _project()["version"]
    assert report["tbb"] is False
    assert report["new"] == ["kernel"]


def test_the_command_line_names_the_missing_extra_and_writes_nothing(tmp_path):
    box = tmp_path / "box.stl"
    trimesh.creation.box((20.0, 20.0, 20.0)).export(box)
    output = tmp_path / "box_castable.obj"
    argv = ["castable", str(box), "--plane", "0,0,1,0", "-o", str(output)]
    code = _hide(["pytetwild"]) + f"from kernel.cli.app import main\nsys.exit(main({argv!r}))\n"
    run = _run_python(code)
    assert run.returncode == 1, run.stderr
    assert "pip install 'fabkernel[deform]'" in run.stderr
    assert "Traceback" not in run.stderr
    assert run.stderr.strip().splitlines() == [run.stderr.strip()]  # refused up front: no stage line before it
    assert sorted(path.name for path in tmp_path.iterdir()) == ["box.stl"]


@pytest.mark.skipif(importlib.util.find_spec("lagrange") is None, reason="needs the ribs extra (adobe-lagrange)")
def test_the_cross_field_loads_after_numbas_parallel_loops_ran():
    """The clash kernel.core.tbb_order exists for: numba's parallel layer first, lagrange after.

    The parallel loop must run on TBB (the fast layer) and that TBB must be
    lagrange's own; then lagrange imports and computes a field.
    """
    code = (
        "import json, numpy as np, numba, trimesh\n"
        "from kernel.casting.deformation.rotation_smoothing import smooth_rotations\n"
        "rotations = np.repeat(np.eye(3)[None], 4, axis=0)\n"
        "smoothed = smooth_rotations(rotations, np.array([[0, 1], [1, 2], [2, 3]]), 0.1, 2)\n"
        "layer = numba.threading_layer()\n"
        "from kernel.reinforcement.cross_field import complete_cross_field\n"
        "sphere = trimesh.creation.icosphere(subdivisions=2)\n"
        "field = complete_cross_field(sphere.vertices, sphere.faces, np.zeros((len(sphere.faces), 3)), np.zeros(len(sphere.faces), bool))\n"
        "tbb = sorted({line.split()[-1] for line in open('/proc/self/maps') if 'libtbb' in line})\n"
        "print(json.dumps({'layer': layer, 'tbb': tbb, 'rotations_kept': bool(np.allclose(smoothed, rotations)),"
        " 'unit': bool(np.allclose(np.linalg.norm(field, axis=1), 1.0))}))\n"
    )
    run = _run_python(code)
    assert run.returncode == 0, run.stderr
    report = json.loads(run.stdout.strip().splitlines()[-1])
    lagrange_folder = str(Path(importlib.util.find_spec("lagrange").origin).parent)
    assert report["layer"] == "tbb"
    assert report["tbb"] and all(path.startswith(lagrange_folder) for path in report["tbb"]), report["tbb"]
    assert report["rotations_kept"] and report["unit"]


@pytest.mark.skipif(importlib.util.find_spec("lagrange") is None, reason="needs the ribs extra (adobe-lagrange)")
def test_without_the_preload_the_clash_is_explained_not_a_bare_loader_error():
    """With the system's TBB loaded first (preload switched off), lagrange can't load: the error says why."""
    code = (
        "import json, numpy as np, numba\n"
        "import kernel.core.tbb_order\nkernel.core.tbb_order.prefer_bundled_tbb = lambda: None\n"
        "from kernel.casting.deformation.rotation_smoothing import smooth_rotations\n"
        "smooth_rotations(np.repeat(np.eye(3)[None], 4, axis=0), np.array([[0, 1], [1, 2]]), 0.1, 1)\n"
        "tbb = sorted({line.split()[-1] for line in open('/proc/self/maps') if 'libtbb.so' in line})\n"
        "from kernel.core.optional import import_optional\n"
        "try:\n    import_optional('lagrange')\n    message = None\n"
        "except ImportError as err:\n    message = str(err)\n"
        "print(json.dumps({'tbb': tbb, 'message': message}))\n"
    )
    run = _run_python(code)
    assert run.returncode == 0, run.stderr
    report = json.loads(run.stdout.strip().splitlines()[-1])
    lagrange_folder = str(Path(importlib.util.find_spec("lagrange").origin).parent)
    if not [path for path in report["tbb"] if not path.startswith(lagrange_folder)]:
        pytest.skip("no system TBB here (Debian's libtbb12): numba fell back to OpenMP, there is no clash")
    assert report["message"] is not None and "an older Intel TBB was loaded first" in report["message"]
    assert "prefer_bundled_tbb" in report["message"]


def _install_size_script(monkeypatch):
    """scripts/install_size.py as a module (registered while the test runs: its dataclass needs that)."""
    spec = importlib.util.spec_from_file_location("install_size", ROOT / "scripts" / "install_size.py")
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, spec.name, module)
    spec.loader.exec_module(module)
    return module


def test_the_default_install_leaves_the_extras_out_and_the_sizes_add_up(monkeypatch):
    """scripts/install_size.py: the default closure holds none of the extras' packages; each extra's
    closure holds its own; the union of the closures is what the default and the additions make."""
    install_size = _install_size_script(monkeypatch)
    project = install_size.project_table()
    default = install_size.closure(install_size.requirements_of(project, ()))
    heavy = {"pytetwild", "pyvista", "vtk", "clarabel", "adobe-lagrange"}
    assert default.missing == set() and heavy.isdisjoint(default.installed)
    assert {"build123d", "numpy", "numba", "manifold3d"} <= set(default.installed)
    added = {}
    for extra in EXTRAS:
        reached = install_size.closure(install_size.requirements_of(project, (extra,)))
        if reached.missing:
            pytest.skip(f"the {extra} extra is not fully installed here: {sorted(reached.missing)}")
        assert set(EXTRAS[extra].distributions) <= set(reached.installed)
        added[extra] = set(reached.installed) - set(default.installed)
    both = install_size.closure(install_size.requirements_of(project, ("all",)))
    assert set(both.installed) == set(default.installed) | added["deform"] | added["ribs"]
    assert both.size() == default.size() + both.size(added["deform"] | added["ribs"]) > default.size()
