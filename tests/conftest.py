"""Shared pytest set-up: hypothesis profiles, the test parts several files use, and
where the real meshes are: shipped in ``tests/data/`` (public domain) or read from
``../shared/meshes`` beside the checkout (CC BY, skipped with a count when absent)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
import trimesh
from hypothesis import HealthCheck, settings

# OCCT booleans take tens of milliseconds; a deadline would only measure the
# machine's noise. Examples are few per test and many tests sample.
settings.register_profile(
    "fabkernel",
    deadline=None,
    max_examples=int(os.environ.get("FABKERNEL_EXAMPLES", "25")),
    suppress_health_check=[HealthCheck.too_slow],
    derandomize=bool(os.environ.get("CI")),
)
settings.load_profile("fabkernel")


@pytest.fixture(scope="session", autouse=True)
def tetrahedra_cache(tmp_path_factory):
    """A folder of cached fTetWild results for this session (``kernel.mesh.tet_cache``), also for the
    command lines the tests run: the user's cache stays untouched and every session starts cold."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("FABKERNEL_CACHE_DIR", str(tmp_path_factory.mktemp("tetrahedra_cache")))
        yield


@pytest.fixture(scope="module")
def notched_cube() -> trimesh.Trimesh:
    """A 3 mm cube with a 1 mm slot through one side (seed 002 Fig. 1a)."""
    cube = trimesh.creation.box(extents=(3, 3, 3))
    cube.apply_translation((1.5, 1.5, 1.5))
    slot = trimesh.creation.box(extents=(1, 4, 1))
    slot.apply_translation((3, 1.5, 1.5))
    part = cube.difference(slot)
    assert part.is_watertight
    return part


SHIPPED_MESHES = Path(__file__).resolve().parent / "data"
"""Public-domain meshes shipped with the tests, as ``<folder>/<file>`` (tests/data/README.md)."""

SHARED_MESHES = Path(__file__).resolve().parents[2] / "shared" / "meshes"
"""The shared mesh collection beside the checkout; absent from a bare clone."""

MESH_LICENCES = {
    "fish": "public domain",
    "spot": "public domain",
    "goathead": "CC BY 3.0",
    "koala": "CC BY 3.0",
    "hand": "CC BY 4.0",
    "penguin": "CC BY 4.0",
    "sphere": "CC BY 4.0",
    "torus": "CC BY 4.0",
    "wingnut": "CC BY 4.0",
}
"""Licence of each folder of ../shared/meshes (its README). Public-domain meshes a test
reads must be shipped in tests/data/, so that only CC-BY ones can skip."""

MESH_NOT_SHIPPED = "mesh, not shipped; needs ../shared/meshes"
"""Words of every skip for an absent shared mesh; the terminal summary counts them."""


def shared_mesh_path(folder: str, file: str) -> Path:
    """The path of the real mesh ``<folder>/<file>``: the shipped copy in tests/data/,
    else the one in ../shared/meshes; skips the calling test when neither is there.

    Raises ValueError for a folder not in ``MESH_LICENCES``, a public-domain mesh that
    is not shipped (ship it, or use its low-resolution version), or a file missing from
    ../shared/meshes when that folder is there (a misspelt name must not pass as a skip)."""
    if folder not in MESH_LICENCES:
        raise ValueError(f"folder = {folder!r}: must be one of {sorted(MESH_LICENCES)}; add its licence to MESH_LICENCES")
    shipped = SHIPPED_MESHES / folder / file
    if shipped.is_file():
        return shipped
    licence = MESH_LICENCES[folder]
    if licence == "public domain":
        raise ValueError(
            f"file = {folder + '/' + file!r}: a public-domain mesh must be shipped in {SHIPPED_MESHES}; "
            "copy it there with its README, or read one that is shipped"
        )
    if not SHARED_MESHES.is_dir():
        pytest.skip(f"{folder}/{file}: {licence} {MESH_NOT_SHIPPED}")
    path = SHARED_MESHES / folder / file
    if not path.is_file():
        raise ValueError(f"file = {folder + '/' + file!r}: not in {SHARED_MESHES}; name one of its files")
    return path


def _skip_reason(report: pytest.TestReport) -> str:
    """The reason text of a skipped test's report."""
    longrepr = report.longrepr
    return longrepr[2] if isinstance(longrepr, tuple) and len(longrepr) == 3 else str(longrepr)


def pytest_terminal_summary(terminalreporter, exitstatus, config) -> None:
    """Says how many tests skipped because a CC-BY mesh is not shipped and ../shared is absent."""
    skipped = terminalreporter.stats.get("skipped", [])
    count = sum(MESH_NOT_SHIPPED in _skip_reason(report) for report in skipped)
    if count:
        tests = "test" if count == 1 else "tests"
        terminalreporter.write_line(f"{count} {tests} skipped: CC-BY meshes not shipped (../shared/meshes absent)")


@pytest.fixture(scope="session")
def shared_mesh():
    """:func:`shared_mesh_path` as a fixture: ``shared_mesh("spot", "spot_low.obj")`` is the mesh's path,
    or the calling test skips (a CC-BY mesh without ../shared/meshes)."""
    return shared_mesh_path


@pytest.fixture(scope="session")
def box_cast():
    """``box_cast(size, divisions, centre)``: a box of size (3,) mm cut into divisions (3,) cubes of
    six tetrahedra each, as a :class:`kernel.casting.deformation.deform.TetrahedralCast` (``tests/tet_grids.py``)."""
    from tet_grids import box_cast as build

    return build


@pytest.fixture(scope="session")
def network_case():
    """``network_case(name)``: (vertices, faces, directions, network) of a case of ``network_cases.CASES``,
    the network built once per session (``tests/reinforcement/network_cases.py``, on the path of the
    reinforcement tests that use it)."""
    from network_cases import built

    return built
