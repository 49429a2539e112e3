"""Tetrahedral meshes of a cast, whose boundary is the design surface (fTetWild).

Seed ``000_4a6205648933b786`` §5.2 deforms the cast with volumetric ARAP on
"a tetrahedral mesh whose boundary is our surface". The seed's TetGen is AGPL;
fTetWild (Hu et al. 2020, the ``pytetwild`` wheel, MPL-2.0) is permissive and
robust: it takes any triangle soup and keeps the inside by winding number. It
does not keep the input triangles: its boundary lies within an *envelope* of
the input, remeshed there. So :class:`TetMesh` keeps both sides: the
tetrahedral mesh's own closed boundary, for the deformation; every input vertex
embedded in a tetrahedron by barycentric coordinates, so a motion of the
tetrahedra carries the input surface along (exact for affine motions); and the
measured Hausdorff distance between the two. fTetWild is not repeatable (its
insertion order is shuffled, fTetWild issue #72): its results are kept in a
cache folder (:mod:`kernel.mesh.tet_cache`). Defaults and measurements: docs/notes/mesh.md.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from kernel.core.errors import GeometryError
from kernel.core.optional import import_optional, require_extra
from kernel.core.parameters import require
from kernel.core.progress import Progress
from kernel.mesh.distance import bounding_box_diagonal, hausdorff_distance, point_triangle_distance
from kernel.mesh.io import check_mesh
from kernel.mesh.primitives import checked_mesh_arrays, face_areas, tet_volumes
from kernel.mesh.tet_cache import cache_folder, cache_key, read_entry, write_entry

ENVELOPE_RATIO = 1e-3
"""Default envelope, relative to the bounding-box diagonal: fTetWild's ``-e`` default.
The boundary then deviates from the input by 5.6e-4 to 6.7e-4 of the diagonal (measured)."""

EDGE_LENGTH_RATIO = 0.05
"""Default target edge length, relative to the bounding-box diagonal: fTetWild's ``-l`` default."""

VOLUME_SLACK = 2.0
"""The tetrahedral volume may differ from a closed input's by at most this many
``envelope * input area`` (the volume between two surfaces an envelope apart is
at most that, to first order)."""

VOLUME_IDENTITY = 1e-9
"""Relative rounding allowed between the sum of tetrahedron volumes and the
volume enclosed by the boundary; they are equal by the divergence theorem."""

INSIDE = 1e-9
"""A point is inside a tetrahedron when no barycentric coordinate is below -INSIDE."""

TICK_SECONDS = 1.0
"""Default interval, s, of the meshing stage's elapsed-time reports: fTetWild runs for
seconds to minutes in one call, and a progress line that does not move looks hung."""

_OUTWARD_FACES = np.array([(1, 2, 3), (0, 3, 2), (0, 1, 3), (0, 2, 1)])
"""The faces of a positively oriented tetrahedron (0, 1, 2, 3), each wound outward."""

_CANDIDATE_TETS = 16
"""Tetrahedra (nearest centroids) tried first when locating a point."""


def _frozen(array, dtype) -> np.ndarray:
    value = np.ascontiguousarray(array, dtype=dtype)
    value.setflags(write=False)
    return value


def boundary_of(tets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The faces used by one tetrahedron only, wound outward, and their tetrahedra.

    Parameters
    ----------
    tets : (t, 4) int
        Positively oriented tetrahedra.

    Returns
    -------
    boundary_faces : (b, 3) int64
    boundary_tets : (b,) int64
    """
    tets = np.asarray(tets, dtype=np.int64)
    faces = tets[:, _OUTWARD_FACES].reshape(-1, 3)
    _, inverse, uses = np.unique(np.sort(faces, axis=1), axis=0, return_inverse=True, return_counts=True)
    lone = np.flatnonzero(uses[inverse.ravel()] == 1)
    return faces[lone], lone // 4


@dataclass(frozen=True, eq=False)
class TetMesh:
    """A tetrahedral mesh of a solid with its boundary and the embedded input surface.

    Attributes
    ----------
    vertices : (n, 3) float64, mm
    tets : (t, 4) int64
        Positively oriented: every signed volume is > 0.
    boundary_faces : (b, 3) int64
        The closed, manifold boundary, wound outward, indexing ``vertices``.
    boundary_tets : (b,) int64
        The tetrahedron each boundary face belongs to.
    surface_vertices : (k,) int64
        Sorted indices of the vertices on the boundary.
    input_tets : (m,) int64
        For each input vertex, the tetrahedron it is embedded in (the one
        containing it, or for a vertex just outside the boundary, the
        tetrahedron of the nearest boundary face).
    input_barycentric : (m, 4) float64
        Its barycentric coordinates there (sum 1; slightly negative
        entries for vertices outside the boundary, a linear extrapolation).
    envelope : float, mm
        fTetWild's envelope: the boundary is within this of the input.
    edge_length : float, mm
        The target edge length given to fTetWild.
    hausdorff : float, mm
        Measured two-sided Hausdorff distance between boundary and input.
    input_volume : float, mm^3
        Enclosed volume of the input; NaN when it is not a valid closed mesh.
    """

    vertices: np.ndarray
    tets: np.ndarray
    boundary_faces: np.ndarray
    boundary_tets: np.ndarray
    surface_vertices: np.ndarray
    input_tets: np.ndarray
    input_barycentric: np.ndarray
    envelope: float
    edge_length: float
    hausdorff: float
    input_volume: float

    @property
    def volumes(self) -> np.ndarray:
        """Signed tetrahedron volumes (t,), mm^3, all > 0."""
        return tet_volumes(self.vertices, self.tets)

    @property
    def volume(self) -> float:
        """Total volume, mm^3; equal to the volume the boundary encloses."""
        return float(self.volumes.sum())

    def input_positions(self, positions=None) -> np.ndarray:
        """The input vertices (m, 3) carried along by a motion of the tetrahedral mesh.

        Parameters
        ----------
        positions : (n, 3) float, mm, optional
            New positions of ``vertices``; default ``vertices`` itself, which
            gives back the input vertices (to rounding).
        """
        positions = self.vertices if positions is None else np.asarray(positions, dtype=np.float64)
        require(positions.shape == self.vertices.shape, "positions", positions.shape, f"must have shape {self.vertices.shape}")
        return np.einsum("mk,mkd->md", self.input_barycentric, positions[self.tets[self.input_tets]])


def _run_ftetwild(vertices, faces, edge_length, envelope, diagonal, simplify, threads,
                  tick: Callable[[float], None] | None = None,
                  tick_seconds: float = TICK_SECONDS) -> tuple[np.ndarray, np.ndarray]:
    """fTetWild's vertices (n, 3) and tetrahedra (t, 4); with ``tick``, run in a worker process
    (:mod:`kernel.mesh.ftetwild_worker`) and ``tick(elapsed seconds)`` called every ``tick_seconds`` meanwhile."""
    settings = dict(edge_length=edge_length, epsilon=envelope / diagonal, simplify=simplify, threads=threads)
    # fTetWild writes debug meshes (__tracked_surface.stl, __cutting.stl) into the
    # working directory: run it in a temporary one, so the user's stays clean.
    with tempfile.TemporaryDirectory(prefix="fabkernel_ftetwild_") as scratch:
        if tick is not None and _is_python(sys.executable):
            tet_vertices, tets = _mesh_in_worker(Path(scratch), vertices, faces, settings, tick, tick_seconds)
        else:
            tet_vertices, tets = _mesh_here(Path(scratch), vertices, faces, settings)
    return np.asarray(tet_vertices, dtype=np.float64), np.asarray(tets, dtype=np.int64).reshape(-1, 4)


def _is_python(executable: str) -> bool:
    """Whether ``executable`` is a Python interpreter (inside FreeCAD it is FreeCAD itself)."""
    return Path(executable).name.lower().startswith("python")


def _mesh_here(scratch: Path, vertices, faces, settings: dict) -> tuple[np.ndarray, np.ndarray]:
    pytetwild = import_optional("pytetwild")  # the deform extra; imports pyvista and VTK, about a second
    previous = os.getcwd()
    os.chdir(scratch)
    try:
        return pytetwild.tetrahedralize(
            vertices, faces.astype(np.int32), edge_length_abs=settings["edge_length"], epsilon=settings["epsilon"],
            simplify=settings["simplify"], num_threads=settings["threads"], quiet=True,
        )
    except Exception as err:  # the extension raises RuntimeError and others
        raise GeometryError(f"fTetWild could not tetrahedralize the surface ({err}); check that it encloses a volume") from err
    finally:
        os.chdir(previous)


def _mesh_in_worker(scratch: Path, vertices, faces, settings: dict, tick: Callable[[float], None],
                    tick_seconds: float) -> tuple[np.ndarray, np.ndarray]:
    """Run :mod:`kernel.mesh.ftetwild_worker` on the surface and wait, ticking; the worker is
    killed if the wait ends any other way (an interrupt, an exception in ``tick``)."""
    import_optional("pytetwild")  # a missing extra fails here, with the install hint, not in the worker
    source, target, log = scratch / "input.npz", scratch / "output.npz", scratch / "stderr.txt"
    np.savez(source, vertices=vertices, faces=faces, **settings)
    package_root = str(Path(__file__).resolve().parents[2])
    environment = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [package_root, os.environ.get("PYTHONPATH")])))
    started = time.perf_counter()
    with open(log, "w") as errors:
        worker = subprocess.Popen([sys.executable, "-m", "kernel.mesh.ftetwild_worker", str(source), str(target)],
                                  cwd=scratch, env=environment, stdin=subprocess.DEVNULL,
                                  stdout=subprocess.DEVNULL, stderr=errors)
        try:
            while True:
                try:
                    status = worker.wait(timeout=tick_seconds)
                    break
                except subprocess.TimeoutExpired:
                    tick(time.perf_counter() - started)
        finally:
            if worker.poll() is None:
                worker.kill()
                worker.wait()
    if status < 0:
        raise GeometryError(f"fTetWild could not tetrahedralize the surface: its worker process was ended by signal "
                            f"{-status} (out of memory?); try a larger edge length or envelope")
    if status != 0:
        lines = [line for line in log.read_text(errors="replace").splitlines() if line.strip()]
        reason = lines[-1] if lines else f"the worker process ended with status {status}"
        raise GeometryError(f"fTetWild could not tetrahedralize the surface ({reason}); check that it encloses a volume")
    with np.load(target) as meshed:
        return meshed["vertices"], meshed["tets"]


def _oriented(tet_vertices: np.ndarray, tets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Drop unused vertices and orient every tetrahedron positively, or raise."""
    if len(tets) == 0:
        raise GeometryError("fTetWild returned no tetrahedra; the surface encloses no volume (is it closed?)")
    used, compact = np.unique(tets, return_inverse=True)
    tet_vertices, tets = tet_vertices[used], compact.reshape(-1, 4)
    volumes = tet_volumes(tet_vertices, tets)
    if volumes.sum() < 0:  # fTetWild's own convention is the mirror image
        tets, volumes = tets[:, [0, 2, 1, 3]], -volumes
    inverted = np.count_nonzero(volumes <= 0)
    if inverted:
        raise GeometryError(
            f"fTetWild returned {inverted} inverted or flat tetrahedra of {len(tets)}; "
            "try a larger envelope or edge length"
        )
    return tet_vertices, tets


def _checked_boundary(tet_vertices: np.ndarray, tets: np.ndarray,
                      allow_touching: bool = False) -> tuple[np.ndarray, np.ndarray]:
    boundary_faces, boundary_tets = boundary_of(tets)
    check = check_mesh(tet_vertices, boundary_faces)
    if allow_touching and check.misoriented_edges <= 2 * check.nonmanifold_edges:
        # Tetrahedra touching along an edge put it in four boundary faces, two each way round.
        check = replace(check, nonmanifold_edges=0, misoriented_edges=0)
    if check.problems():
        problems = "; ".join(check.problems())
        raise GeometryError(
            f"the tetrahedral mesh's boundary is not a valid closed surface: {problems}; fTetWild's winding-number "
            "filter can leave tetrahedra touching along an edge where the input is open: close it "
            "(kernel.mesh.io.read_mesh(path, repair=True)) or try another envelope"
        )
    enclosed = check.volume
    total = float(tet_volumes(tet_vertices, tets).sum())
    if abs(total - enclosed) > VOLUME_IDENTITY * abs(enclosed):
        raise GeometryError(
            f"the tetrahedra fill {total:.9g} mm^3 but their boundary encloses {enclosed:.9g} mm^3: "
            "they overlap; try a larger envelope"
        )
    return boundary_faces, boundary_tets


def _checked_volume(vertices, faces, tet_volume: float, envelope: float) -> float:
    """The input's volume (NaN if it is not a valid closed mesh), checked against the tetrahedra's."""
    check = check_mesh(vertices, faces)
    if check.problems():
        return float("nan")
    allowed = VOLUME_SLACK * envelope * float(face_areas(vertices, faces).sum())
    if abs(tet_volume - check.volume) > allowed:
        raise GeometryError(
            f"the tetrahedra fill {tet_volume:.6g} mm^3 but the input encloses {check.volume:.6g} mm^3 "
            f"(more than {allowed:.3g} mm^3 apart); fTetWild lost part of the shape: try a smaller envelope"
        )
    return float(check.volume)


def locate_points(points, vertices, tets, boundary_faces, boundary_tets) -> tuple[np.ndarray, np.ndarray]:
    """Embed points in a tetrahedral mesh: a tetrahedron and barycentric coordinates each.

    A point inside the mesh gets a tetrahedron that contains it (all
    coordinates >= -``INSIDE``); a point outside gets the tetrahedron of the
    nearest boundary face and coordinates that extrapolate linearly.

    Parameters
    ----------
    points : (k, 3) float, mm
    vertices : (n, 3) float, mm
    tets : (t, 4) int, positively oriented
    boundary_faces : (b, 3) int
    boundary_tets : (b,) int

    Returns
    -------
    tet_of_point : (k,) int64
    barycentric : (k, 4) float64
        ``points == einsum("kc,kcd->kd", barycentric, vertices[tets[tet_of_point]])``.
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    corners = vertices[tets]
    inverse = np.linalg.inv(np.transpose(corners[:, 1:] - corners[:, :1], (0, 2, 1)))
    tree = cKDTree(corners.mean(axis=1))

    def coordinates(point_index: np.ndarray, tet_index: np.ndarray) -> np.ndarray:
        local = np.einsum("...ij,...j->...i", inverse[tet_index], points[point_index] - corners[tet_index, 0])
        return np.concatenate([1.0 - local.sum(axis=-1, keepdims=True), local], axis=-1)

    tet_of_point = np.full(len(points), -1, dtype=np.int64)
    pending = np.arange(len(points))
    count = _CANDIDATE_TETS
    while pending.size and count <= 4 * _CANDIDATE_TETS:
        _, nearest = tree.query(points[pending], k=min(count, len(tets)))
        nearest = nearest.reshape(len(pending), -1)
        margin = coordinates(pending[:, None], nearest).min(axis=-1)
        best = margin.argmax(axis=1)
        inside = margin[np.arange(len(pending)), best] >= -INSIDE
        tet_of_point[pending[inside]] = nearest[inside, best[inside]]
        pending = pending[~inside]
        count *= 4
    if pending.size:  # outside the mesh (within the envelope): the nearest boundary face's tetrahedron
        face_corners = vertices[boundary_faces]
        _, nearest = cKDTree(face_corners.mean(axis=1)).query(points[pending], k=min(8, len(boundary_faces)))
        nearest = nearest.reshape(len(pending), -1)
        candidate = face_corners[nearest]
        distance = point_triangle_distance(
            points[pending, None], candidate[:, :, 0], candidate[:, :, 1], candidate[:, :, 2]
        )
        tet_of_point[pending] = boundary_tets[nearest[np.arange(len(pending)), distance.argmin(axis=1)]]
    return tet_of_point, coordinates(np.arange(len(points)), tet_of_point)


def tetrahedralize(
    vertices,
    faces,
    edge_length: float | None = None,
    envelope: float | None = None,
    simplify: bool = False,
    threads: int = 0,
    allow_touching: bool = False,
    progress: Progress | None = None,
    tick_seconds: float = TICK_SECONDS,
    cache: bool = True,
) -> TetMesh:
    """Tetrahedralize the solid a triangle surface encloses, with fTetWild.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int
        The surface; best closed and outward, but fTetWild takes any triangle
        soup and keeps what its winding number calls inside.
    edge_length : float, mm, optional
        Target edge length of the tetrahedra; default 1/20 of the bounding-box
        diagonal (``EDGE_LENGTH_RATIO``). Smaller gives more tetrahedra inside;
        near the surface the envelope sets the size.
    envelope : float, mm, optional
        Largest distance of the boundary from the input; default 1e-3 of the
        bounding-box diagonal (``ENVELOPE_RATIO``). Smaller follows the input
        more closely, with more boundary faces and a longer run.
    simplify : bool, default False
        Let fTetWild first simplify the input within the envelope. On Spot
        (23k faces) that edge collapse alone takes 25-30 s and the result is
        the same size, so it is off; it may pay on much denser scans.
    threads : int, default 0
        Threads for fTetWild; 0 uses every core. Several threads may give
        slightly different (equally valid) meshes from run to run.
    allow_touching : bool, default False
        Accept tetrahedra that touch along an edge (a boundary edge in four
        faces). Where two walls of the input come closer than the envelope
        (a narrow wedge between ribs that meet at a vertex), fTetWild may
        fill part of the gap and leave such edges (the rib-reinforced
        cantilever plate at edge 1 mm: 7 at an envelope of 1/50 of the edge,
        still 2 at 1/200). A finite-element solve assembles those
        tetrahedra like any others; a deformation that needs the boundary
        as a surface should keep this off.
    progress : callable, optional
        ``progress(done, total, message)``. With it, fTetWild runs in a worker
        process (:mod:`kernel.mesh.ftetwild_worker`; its extension holds the GIL,
        so no thread could report meanwhile) and the meshing stage reports
        ``"fTetWild: meshing <m> faces, <s> s"`` every ``tick_seconds`` from
        the calling thread; none after the call returns. Inside FreeCAD,
        whose ``sys.executable`` is not Python, it runs in process, unticked.
    tick_seconds : float, s, default ``TICK_SECONDS``
        Interval of those reports.
    cache : bool, default True
        Reuse fTetWild's result for the same surface and settings from the
        cache folder (:mod:`kernel.mesh.tet_cache`; off also with
        ``FABKERNEL_CACHE_DIR=off``), reporting ``"fTetWild: tetrahedra from
        the cache (<path>)"``, and store a new one there.

    Returns
    -------
    TetMesh

    Raises
    ------
    ParameterError
        Malformed arrays or a non-positive edge length or envelope.
    GeometryError
        fTetWild failed, or its result has inverted tetrahedra, a boundary
        that is not closed, manifold and outward, or (for a closed input)
        a volume further from the input's than the envelope allows.
    ImportError
        pytetwild or pyvista is not installed (a MissingExtraError naming
        the ``deform`` extra).
    """
    vertices, faces = checked_mesh_arrays(vertices, faces, min_vertices=4, min_faces=4)
    used, compact_faces = np.unique(faces, return_inverse=True)
    diagonal = bounding_box_diagonal(vertices[used])  # the diagonal fTetWild measures its envelope by
    require(diagonal > 0, "vertices", diagonal, "must span a bounding box of non-zero diagonal")
    edge_length = EDGE_LENGTH_RATIO * diagonal if edge_length is None else float(edge_length)
    envelope = ENVELOPE_RATIO * diagonal if envelope is None else float(envelope)
    require(edge_length > 0, "edge_length", edge_length, "must be > 0 mm")
    require(0 < envelope < diagonal, "envelope", envelope, f"must be in (0, {diagonal:.6g}) mm, the bounding-box diagonal")
    require(isinstance(threads, (int, np.integer)) and threads >= 0, "threads", threads, "must be a whole number >= 0")
    require(tick_seconds > 0, "tick_seconds", tick_seconds, "must be > 0 s")
    total = 4

    def report(done: int, message: str) -> None:
        if progress is not None:
            progress(done, total, message)

    require_extra("deform")  # a missing extra fails alike with a cache hit
    surface = (vertices[used], compact_faces.reshape(-1, 3))
    folder = cache_folder() if cache else None
    entry = None if folder is None else folder / f"{cache_key(*surface, edge_length, envelope / diagonal, simplify)}.npz"
    started = time.perf_counter()
    meshed = None if entry is None else read_entry(entry)
    stage = "read"
    if meshed is not None:
        report(0, f"fTetWild: tetrahedra from the cache ({entry})")
    else:
        stage = "meshed"
        report(0, f"fTetWild: tetrahedralizing {len(faces)} faces (edge {edge_length:.4g} mm, envelope {envelope:.3g} mm)")

        def tick(seconds: float) -> None:
            report(0, f"fTetWild: meshing {len(faces)} faces, {seconds:.0f} s")

        meshed = _run_ftetwild(*surface, edge_length, envelope, diagonal, bool(simplify), threads,
                               tick if progress is not None else None, tick_seconds)
        if entry is not None:
            write_entry(entry, *meshed)  # best effort: an unwritable folder only loses the reuse
    tet_vertices, tets = _oriented(*meshed)
    report(1, f"{stage} in {time.perf_counter() - started:.0f} s; checking {len(tets)} tetrahedra and their boundary")
    boundary_faces, boundary_tets = _checked_boundary(tet_vertices, tets, allow_touching)
    input_volume = _checked_volume(vertices, faces, float(tet_volumes(tet_vertices, tets).sum()), envelope)
    report(2, f"embedding {len(vertices)} input vertices")
    input_tets, input_barycentric = locate_points(vertices, tet_vertices, tets, boundary_faces, boundary_tets)
    report(3, "measuring the Hausdorff distance between boundary and input")
    hausdorff = hausdorff_distance(vertices, faces, tet_vertices, boundary_faces)
    report(4, f"{len(tets)} tetrahedra, {len(boundary_faces)} boundary faces, Hausdorff {hausdorff:.3g} mm")
    return TetMesh(
        vertices=_frozen(tet_vertices, np.float64),
        tets=_frozen(tets, np.int64),
        boundary_faces=_frozen(boundary_faces, np.int64),
        boundary_tets=_frozen(boundary_tets, np.int64),
        surface_vertices=_frozen(np.unique(boundary_faces), np.int64),
        input_tets=_frozen(input_tets, np.int64),
        input_barycentric=_frozen(input_barycentric, np.float64),
        envelope=envelope,
        edge_length=edge_length,
        hausdorff=hausdorff,
        input_volume=input_volume,
    )
