"""An independent finite-element check of reinforced shells (thesis 003 ch. 3, Table 3.2).

The rib layout is optimized on fabkernel's own beam-network model; this
module measures it with one that shares nothing with it: the closed solid is
tetrahedralized by fTetWild (:func:`kernel.mesh.tetrahedra.tetrahedralize`) and
solved as a 3-D linear elastic body with scikit-fem (BSD-3) quadratic
tetrahedra, integrated exactly. The default edge length is the solid's mean
thickness (quadratic elements need no two layers through a thin wall); each
force is spread as a traction over a patch, so the compliance is finite and
converges. SuperLU with a symmetric minimum-degree ordering solves the
system; ``solver="cholmod"`` (the opt-in ``fea-large`` extra, GPL-linked)
factors past a million DOF. :func:`linear_elastic_compliance` gives the
compliances of Table 3.2's ``c_eq / c``. The choices, the solvers tried and
their timings: ``docs/notes/reinforcement.md``.

Units: mm, N, MPa (N/mm^2); compliance in N mm.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix, tril
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from kernel.core.errors import GeometryError
from kernel.mesh.io import MeshError, check_mesh
from kernel.core.parameters import check_positive, require
from kernel.reinforcement.fea.plain_shell_mesh import equal_volume_slab_tets, triangle_areas
from kernel.core.progress import Progress

Supports = Callable[[np.ndarray], np.ndarray] | tuple

ENVELOPE_PER_EDGE = 1.0 / 50.0
"""fTetWild's envelope as a fraction of the edge length: fTetWild's own default
ratio (envelope 1e-3 and edge 1/20 of the bounding-box diagonal)."""

RESIDUAL = 1e-6
"""Largest relative residual ``|K u - f| / |f|`` accepted from the direct solve;
a sound factorization leaves about 1e-7 on the meshes measured."""

FLAT_TET = 1e-12
"""A tetrahedron below this fraction of the mean volume is flat: its Jacobian
cannot be inverted (scikit-fem would fill the stiffness with NaN)."""

SOLVERS = ("superlu", "cholmod")
"""The direct solvers of the condensed system (see the module notes): scipy's
SuperLU, the default, and CHOLMOD, which needs the ``fea-large`` extra."""

_STAGES = 3


@dataclass(frozen=True)
class FeaResult:
    """A linear elastic solve of a solid under point loads.

    Attributes
    ----------
    compliance : float, N mm
        ``f . u``, the work of the nodal loads on their displacements;
        equal to ``sum(forces * load_displacements)``.
    load_displacements : (k, 3) float64, mm
        For each load, the mean displacement over the boundary patch its
        force is spread on (traction-weighted).
    dof_count : int
        Degrees of freedom of the finite-element space (3 per node).
    free_dof_count : int
        Those not fixed by the supports: the size of the solved system.
    tet_count : int
    fixed_node_count : int
    volume : float, mm^3
        Volume of the tetrahedral mesh.
    edge_length : float, mm
        fTetWild's target edge length (NaN for a given tetrahedral mesh).
    load_radius : float, mm
    seconds : dict[str, float]
        Wall time of "mesh" (0 for a given tetrahedral mesh), "assemble"
        and "solve".
    """

    compliance: float
    load_displacements: np.ndarray
    dof_count: int
    free_dof_count: int
    tet_count: int
    fixed_node_count: int
    volume: float
    edge_length: float
    load_radius: float
    seconds: dict

    @property
    def total_seconds(self) -> float:
        """Wall time of the whole check, s."""
        return float(sum(self.seconds.values()))


def _skfem():
    try:
        import skfem  # noqa: PLC0415 - optional: only this check needs it
        from skfem.models.elasticity import lame_parameters, linear_elasticity  # noqa: PLC0415
    except ImportError as err:
        raise ImportError("the finite-element check needs scikit-fem: pip install 'scikit-fem>=12'") from err
    return skfem, lame_parameters, linear_elasticity


def _checked_material(youngs_modulus, poisson_ratio) -> tuple[float, float]:
    youngs_modulus = check_positive("youngs_modulus", youngs_modulus)
    require(
        isinstance(poisson_ratio, (int, float)) and -1.0 < poisson_ratio < 0.5,
        "poisson_ratio",
        poisson_ratio,
        "must be a number in (-1, 0.5)",
    )
    return youngs_modulus, float(poisson_ratio)


def _checked_loads(loads) -> tuple[np.ndarray, np.ndarray]:
    require(isinstance(loads, (tuple, list)) and len(loads) == 2, "loads", type(loads).__name__,
            "must be a pair (points (k, 3) mm, forces (k, 3) N)")
    points = np.asarray(loads[0], dtype=np.float64)
    forces = np.asarray(loads[1], dtype=np.float64)
    require(points.ndim == 2 and points.shape[1] == 3 and len(points) >= 1, "load points", points.shape,
            "must have shape (k, 3), k >= 1")
    require(forces.shape == points.shape, "load forces", forces.shape, f"must have the points' shape {points.shape}")
    require(bool(np.isfinite(points).all() and np.isfinite(forces).all()), "loads", "non-finite", "must be finite")
    require(bool(np.abs(forces).sum() > 0), "load forces", "all zero", "must not all be zero")
    return points, forces


def _fixed_nodes(fixed, node_locations: np.ndarray) -> np.ndarray:
    """Boolean (n,) mask of the nodes the supports hold."""
    if callable(fixed):
        mask = np.asarray(fixed(node_locations.copy()))
        require(mask.shape == (len(node_locations),) and mask.dtype == bool, "fixed",
                f"returned {mask.shape} {mask.dtype}",
                f"must return a boolean array of shape ({len(node_locations)},) for points (n, 3)")
        if not mask.any():
            raise ValueError("supports are missing: fixed(points) selected no node of the tetrahedral mesh")
        return mask
    require(isinstance(fixed, (tuple, list)) and len(fixed) == 2, "fixed", type(fixed).__name__,
            "must be a callable on (n, 3) points or a pair (support points (k, 3) mm, radius mm)")
    points = np.asarray(fixed[0], dtype=np.float64).reshape(-1, 3)
    radius = check_positive("support radius", fixed[1])
    require(len(points) >= 1 and bool(np.isfinite(points).all()), "support points", points.shape,
            "must be finite, k >= 1")
    distance, _ = cKDTree(points).query(node_locations)
    mask = distance <= radius
    if not mask.any():
        raise ValueError(
            f"supports are missing: no node of the tetrahedral mesh is within the support radius {radius:g} mm "
            f"of the {len(points)} support points (the nearest is {distance.min():.4g} mm away)"
        )
    return mask


def _check_held(tets: np.ndarray, node_vertices: np.ndarray, node_locations: np.ndarray, mask: np.ndarray) -> None:
    """Raise unless every connected piece is held at three or more nodes not on one line."""
    vertex_count = int(tets.max()) + 1
    pairs = tets[:, [0, 1, 1, 2, 2, 3, 3, 0, 0, 2, 1, 3]].reshape(-1, 2)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(vertex_count, vertex_count))
    _, vertex_piece = connected_components(graph, directed=False)
    node_piece = vertex_piece[node_vertices]
    used = np.unique(vertex_piece[tets[:, 0]])
    loose = [piece for piece in used if not mask[node_piece == piece].any()]
    if loose:
        raise ValueError(f"supports are missing on {len(loose)} of the solid's {len(used)} pieces: each must be held")
    for piece in used:
        held = node_locations[mask & (node_piece == piece)]
        spread = np.linalg.svd(held - held.mean(axis=0), compute_uv=False) if len(held) >= 3 else np.zeros(1)
        scale = max(float(np.ptp(node_locations, axis=0).max()), 1e-300)
        if len(spread) < 2 or spread[1] <= 1e-9 * scale * np.sqrt(len(held)):
            raise ValueError(
                f"supports hold {len(held)} nodes on one line: the solid can turn about it; widen the supports"
            )


def _load_patches(points, boundary_vertices, boundary_triangles, load_radius):
    """Pairs (load, boundary triangle) within ``load_radius``, and each pair's weight (sum 1 per load)."""
    from kernel.mesh.distance import point_triangle_distance  # noqa: PLC0415 - numba, compiled once

    corners = boundary_vertices[boundary_triangles]
    centroids = corners.mean(axis=1)
    reach = load_radius + float(np.linalg.norm(corners - centroids[:, None], axis=2).max())
    candidates = cKDTree(centroids).query_ball_point(points, reach)
    load_index = np.repeat(np.arange(len(points)), [len(found) for found in candidates])
    triangle_index = np.fromiter((t for found in candidates for t in found), dtype=np.int64, count=len(load_index))
    distance = point_triangle_distance(points[load_index], *np.moveaxis(corners[triangle_index], 1, 0))
    near = distance <= load_radius
    load_index, triangle_index = load_index[near], triangle_index[near]
    reached = np.bincount(load_index, minlength=len(points)) > 0
    if not reached.all():
        first = int(np.flatnonzero(~reached)[0])
        raise ValueError(
            f"load {first} at {points[first].round(4).tolist()} mm is more than load_radius = {load_radius:g} mm "
            f"from the solid's surface ({int((~reached).sum())} loads are); move it onto the surface"
        )
    areas = triangle_areas(boundary_vertices, boundary_triangles)[triangle_index]
    return load_index, triangle_index, areas / np.bincount(load_index, weights=areas)[load_index]


def solve_compliance(
    tet_vertices,
    tets,
    *,
    fixed: Supports,
    loads: tuple,
    youngs_modulus: float,
    poisson_ratio: float,
    order: int = 2,
    load_radius: float | None = None,
    solver: str = "superlu",
    progress: Progress | None = None,
) -> FeaResult:
    """Compliance of a tetrahedral mesh under point loads, by scikit-fem.

    Parameters
    ----------
    tet_vertices : (n, 3) float, mm
    tets : (t, 4) int
        The solid; orientation is free, vertices in no tetrahedron are dropped.
    fixed : callable or (points, radius)
        The supports: ``fixed(points) -> (n,) bool`` on the coordinates
        (n, 3) mm of the finite-element nodes, or a pair of support points (k, 3) mm and a radius (mm)
        that holds every node within it of any of them. Selected nodes are
        fixed in x, y and z.
    loads : (points, forces)
        Points (k, 3) mm on or near the surface, forces (k, 3) N. Each
        force is a uniform traction on the boundary triangles within
        ``load_radius`` of its point.
    youngs_modulus : float, MPa
    poisson_ratio : float, in (-1, 0.5)
    order : {1, 2}, default 2
        Polynomial order of the tetrahedra (2: quadratic, ten nodes).
    load_radius : float, mm, optional
        Radius of the patch each force is spread on; default the mean edge
        length of the boundary triangles.
    solver : {"superlu", "cholmod"}, default "superlu"
        The direct solver (:data:`SOLVERS`); "cholmod" needs the
        ``fea-large`` extra and handles millions of DOF.
    progress : callable, optional
        ``progress(done, total, message)``.

    Returns
    -------
    FeaResult
        With ``edge_length`` NaN and ``seconds["mesh"]`` 0.

    Raises
    ------
    ValueError
        Bad arguments, supports that select no node, leave a piece of the
        solid free or hold it only along a line, or a load farther than
        ``load_radius`` from the surface.
    GeometryError
        Flat tetrahedra, or the factorization failed or left a large
        residual (near-degenerate tetrahedra).
    ImportError
        ``solver="cholmod"`` without cholespy installed.
    """
    skfem, lame_parameters, linear_elasticity = _skfem()
    tet_vertices = np.asarray(tet_vertices, dtype=np.float64)
    tets = np.asarray(tets)
    require(tet_vertices.ndim == 2 and tet_vertices.shape[1] == 3 and bool(np.isfinite(tet_vertices).all()),
            "tet_vertices", tet_vertices.shape, "must be a finite (n, 3) array")
    require(tets.ndim == 2 and tets.shape[1] == 4 and len(tets) >= 1 and np.issubdtype(tets.dtype, np.integer),
            "tets", tets.shape, "must be an integer (t, 4) array, t >= 1")
    require(int(tets.min()) >= 0 and int(tets.max()) < len(tet_vertices), "tets", (int(tets.min()), int(tets.max())),
            f"must index the {len(tet_vertices)} vertices")
    require(order in (1, 2), "order", order, "must be 1 (linear) or 2 (quadratic)")
    require(solver in SOLVERS, "solver", solver, f"must be one of {', '.join(SOLVERS)}")
    factorize = _FACTORIZERS[solver]()  # an ImportError now, not after the assembly
    youngs_modulus, poisson_ratio = _checked_material(youngs_modulus, poisson_ratio)
    points, forces = _checked_loads(loads)
    used, compact = np.unique(tets, return_inverse=True)  # a vertex in no tetrahedron has no stiffness
    tet_vertices, tets = np.ascontiguousarray(tet_vertices[used]), compact.reshape(-1, 4)
    volumes = _tet_volumes(tet_vertices, tets)
    flat = np.count_nonzero(volumes <= FLAT_TET * volumes.mean())
    if flat:
        raise GeometryError(f"{flat} of the {len(tets)} tetrahedra are flat (no volume); remesh the solid")

    def report(done: int, message: str) -> None:
        if progress is not None:
            progress(done, _STAGES, message)

    report(0, f"holding the supports and spreading {len(points)} loads")
    started = time.perf_counter()
    mesh = skfem.MeshTet(np.ascontiguousarray(tet_vertices.T), np.ascontiguousarray(tets.T, dtype=np.int64))
    scalar = skfem.ElementTetP2() if order == 2 else skfem.ElementTetP1()
    basis = skfem.Basis(mesh, skfem.ElementVector(scalar), intorder=2 * (order - 1))
    # Nodes: the vertices, then (quadratic) the edge midpoints; each with its x, y, z dofs.
    node_dofs = basis.nodal_dofs.T
    node_vertices = np.arange(mesh.nvertices)
    if order == 2:
        node_dofs = np.concatenate([node_dofs, basis.edge_dofs.T])
        node_vertices = np.concatenate([node_vertices, mesh.edges[0]])
    node_locations = np.ascontiguousarray(basis.doflocs[:, node_dofs[:, 0]].T)
    held = _fixed_nodes(fixed, node_locations)
    _check_held(mesh.t.T, node_vertices, node_locations, held)

    boundary = mesh.boundary_facets()
    triangles = mesh.facets[:, boundary].T
    if load_radius is None:
        sides = tet_vertices[triangles] - tet_vertices[np.roll(triangles, 1, axis=1)]
        load_radius = float(np.linalg.norm(sides, axis=2).mean())
    load_radius = check_positive("load_radius", load_radius)
    load_index, triangle_index, weight = _load_patches(points, tet_vertices, triangles, load_radius)
    # Consistent loads of a uniform traction on a triangle: a third on each edge
    # midpoint (quadratic) or corner (linear); the patch mean of u uses the same weights.
    patch_nodes = (basis.edge_dofs[:, mesh.f2e[:, boundary].T] if order == 2 else basis.nodal_dofs[:, triangles])
    patch_dofs = np.moveaxis(patch_nodes[:, triangle_index], 0, -1)  # (pairs, 3 nodes, 3 directions)
    share = weight / 3.0
    nodal_loads = np.zeros(basis.N)
    np.add.at(nodal_loads, patch_dofs, share[:, None, None] * forces[load_index][:, None, :])
    report(1, f"assembling {len(tets)} tetrahedra, {basis.N} DOF")

    stiffness = linear_elasticity(*lame_parameters(youngs_modulus, poisson_ratio)).assemble(basis)
    assembled = time.perf_counter()
    fixed_dofs = node_dofs[held].ravel()
    free = np.setdiff1d(np.arange(basis.N), fixed_dofs)
    report(2, f"solving for {len(free)} free DOF ({solver})")
    lower = tril(stiffness[free][:, free], format="csc")
    del stiffness  # the factorization needs the room
    displacement = np.zeros(basis.N)
    displacement[free] = _solve(lower, nodal_loads[free], factorize)
    solved = time.perf_counter()

    load_displacements = np.zeros((len(points), 3))
    np.add.at(load_displacements, load_index, (share[:, None, None] * displacement[patch_dofs]).sum(axis=1))
    report(3, f"compliance {nodal_loads @ displacement:.6g} N mm")
    return FeaResult(
        compliance=float(nodal_loads @ displacement),
        load_displacements=load_displacements,
        dof_count=int(basis.N),
        free_dof_count=int(len(free)),
        tet_count=int(len(tets)),
        fixed_node_count=int(held.sum()),
        volume=float(volumes.sum()),
        edge_length=float("nan"),
        load_radius=load_radius,
        seconds={"mesh": 0.0, "assemble": assembled - started, "solve": solved - assembled},
    )


def _tet_volumes(vertices: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """(t,) unsigned tetrahedron volumes, mm^3."""
    corners = vertices[tets]
    return np.abs(np.linalg.det(corners[:, 1:] - corners[:, :1])) / 6.0


def _solve(lower, right_hand_side: np.ndarray, factorize) -> np.ndarray:
    """Solve the symmetric positive definite system given by its lower triangle (CSC); check the residual.

    ``factorize(lower)`` returns ``solve(b) -> x`` (:data:`_FACTORIZERS`).
    """
    try:
        solution = factorize(lower)(right_hand_side)
    except (RuntimeError, ValueError) as err:  # "Factor is exactly singular", "not positive definite"
        raise GeometryError(
            f"the stiffness matrix could not be factorized ({err}); check the mesh for flat tetrahedra"
        ) from err
    residual = np.linalg.norm(_symmetric_product(lower, solution) - right_hand_side) / np.linalg.norm(right_hand_side)
    if not np.isfinite(residual) or residual > RESIDUAL:
        raise GeometryError(
            f"the elastic solve left a relative residual of {residual:.3g} (more than {RESIDUAL:g}): "
            "the stiffness is near singular; check the mesh for flat tetrahedra"
        )
    return solution


def _symmetric_product(lower, vector: np.ndarray) -> np.ndarray:
    """``A x`` for the symmetric ``A`` whose lower triangle (diagonal included) is ``lower``."""
    return lower @ vector + lower.T @ vector - lower.diagonal() * vector


def _superlu():
    """SuperLU with a symmetric minimum degree ordering and diagonal pivots, on the whole matrix."""
    from scipy.sparse.linalg import splu  # noqa: PLC0415

    def factorize(lower):
        whole = (lower + tril(lower, k=-1, format="csc").T).tocsc()
        return splu(whole, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                    options={"SymmetricMode": True}).solve

    return factorize


def _cholmod():
    """CHOLMOD's supernodal Cholesky through cholespy, on the lower triangle."""
    try:
        from cholespy import CholeskySolverD, MatrixType  # noqa: PLC0415
    except ImportError as err:
        raise ImportError(
            "solver='cholmod' needs cholespy: pip install 'fabkernel[fea-large]' (GPL-2+, see kernel.reinforcement.fea.solid)"
        ) from err

    def factorize(lower):
        require(lower.nnz < 2**31, "matrix", lower.nnz, "has too many nonzeros for CHOLMOD's 32-bit indices")
        factor = CholeskySolverD(lower.shape[0], lower.indptr.astype(np.int32), lower.indices.astype(np.int32),
                                 lower.data, MatrixType.CSC)

        def solve(right_hand_side):
            solution = np.zeros_like(right_hand_side)
            factor.solve(np.ascontiguousarray(right_hand_side), solution)
            return solution

        return solve

    return factorize


_FACTORIZERS = {"superlu": _superlu, "cholmod": _cholmod}


def mean_thickness(vertices, faces) -> float:
    """``2 V / A`` of a closed surface, mm: the thickness of a thin slab it bounds.

    The default edge length of :func:`linear_elastic_compliance`; for a
    ribbed shell it lies between the shell's and the ribs' thickness.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int
    """
    vertices, faces = np.asarray(vertices, dtype=np.float64), np.asarray(faces)
    volume = abs(check_mesh(vertices, faces).volume)
    return 2.0 * volume / float(triangle_areas(vertices, faces).sum())


def linear_elastic_compliance(
    vertices,
    faces,
    *,
    fixed: Supports,
    loads: tuple,
    youngs_modulus: float,
    poisson_ratio: float,
    edge_length: float | None = None,
    order: int = 2,
    load_radius: float | None = None,
    solver: str = "superlu",
    progress: Progress | None = None,
) -> FeaResult:
    """Tetrahedralize a closed solid with fTetWild and solve it by scikit-fem.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int
        A closed surface (a reinforced shell, a slab).
    fixed : callable or (points, radius)
        The supports; see :func:`solve_compliance`.
    loads : (points, forces)
        Points (k, 3) mm and forces (k, 3) N; see :func:`solve_compliance`.
    youngs_modulus : float, MPa
    poisson_ratio : float, in (-1, 0.5)
    edge_length : float, mm, optional
        fTetWild's target edge length; default :func:`mean_thickness`. The
        envelope is ``ENVELOPE_PER_EDGE`` of it. Tetrahedra touching along
        an edge are accepted (:func:`kernel.mesh.tetrahedra.tetrahedralize`'s
        ``allow_touching``): the stiffness assembles them like any others.
    order : {1, 2}, default 2
    load_radius : float, mm, optional
        Default the edge length. Pass the same value for solids that are
        compared (a patch of fixed size converges under refinement).
    solver : {"superlu", "cholmod"}, default "superlu"
        See :func:`solve_compliance`.
    progress : callable, optional
        ``progress(done, total, message)``, done counting 0..4.

    Returns
    -------
    FeaResult

    Raises
    ------
    MeshError
        The surface is not closed.
    ValueError
        Bad arguments or supports, as in :func:`solve_compliance`.
    GeometryError
        fTetWild or the solve failed.
    """
    from kernel.mesh.tetrahedra import tetrahedralize  # noqa: PLC0415 - imports pytetwild (VTK)

    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces)
    require(vertices.ndim == 2 and vertices.shape[1] == 3, "vertices", vertices.shape, "must have shape (n, 3)")
    require(faces.ndim == 2 and faces.shape[1] == 3 and len(faces) >= 4 and np.issubdtype(faces.dtype, np.integer),
            "faces", faces.shape, "must be an integer (m, 3) array, m >= 4")
    check = check_mesh(vertices, faces.astype(np.int64))
    if check.boundary_edges:
        raise MeshError(
            f"the solid's surface is not closed: {check.boundary_edges} boundary edges; a finite-element solid "
            "needs a watertight surface (thicken an open shell with equal_volume_slab)"
        )
    edge_length = mean_thickness(vertices, faces) if edge_length is None else check_positive("edge_length", edge_length)
    load_radius = edge_length if load_radius is None else check_positive("load_radius", load_radius)
    total = _STAGES + 1

    def report(done: int, message: str) -> None:
        if progress is not None:
            progress(done, total, message)

    report(0, f"fTetWild: edge {edge_length:.4g} mm")
    started = time.perf_counter()
    tet_mesh = tetrahedralize(vertices, faces, edge_length=edge_length, envelope=ENVELOPE_PER_EDGE * edge_length,
                              allow_touching=True)
    meshed = time.perf_counter()
    result = solve_compliance(
        tet_mesh.vertices,
        tet_mesh.tets,
        fixed=fixed,
        loads=loads,
        youngs_modulus=youngs_modulus,
        poisson_ratio=poisson_ratio,
        order=order,
        load_radius=load_radius,
        solver=solver,
        progress=None if progress is None else (lambda done, _, message: report(done + 1, message)),
    )
    return FeaResult(
        **{**result.__dict__, "edge_length": edge_length, "seconds": {**result.seconds, "mesh": meshed - started}}
    )


def plain_shell_compliance(surface_vertices, surface_faces, *, volume: float, edge_length: float,
                           side: str = "both", **solve) -> FeaResult:
    """The equal-volume plain shell meshed as prisms (:func:`equal_volume_slab_tets`) and solved.

    ``solve`` holds :func:`solve_compliance`'s keywords (supports, loads,
    material, ...). The result records ``edge_length`` and the meshing time,
    as :func:`linear_elastic_compliance` does for fTetWild's meshes.
    """
    started = time.perf_counter()
    tet_vertices, tets = equal_volume_slab_tets(surface_vertices, surface_faces, volume, edge_length, side)
    meshed = time.perf_counter() - started
    result = solve_compliance(tet_vertices, tets, **solve)
    return FeaResult(**{**result.__dict__, "edge_length": edge_length, "seconds": {**result.seconds, "mesh": meshed}})
