"""The exact mode: candidate parting directions and their castability (seed 002 §4.2).

Runs the stages of :mod:`kernel.casting.analysis.exact` in order: the lemma's
pairs, their regions and pruning polygons, the regions' arcs folded and
pruned in chunks of pairs (so only the kept pieces stay in memory), then the
arcs' crossings. The candidates are tested with the visibility test of §3.1
(:class:`kernel.casting.analysis.visibility.DirectionTester`): the exact mode,
next to the approximate candidate sets of
:func:`kernel.casting.analysis.report.candidate_directions`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from kernel.casting.analysis.exact.arrangement import Pieces, fold_arcs, piece_crossings
from kernel.casting.analysis.exact.lemma import potentially_interacting_pairs
from kernel.casting.analysis.exact.pruning import covered_pieces, covered_points, noncastable_polygons, polygon_index
from kernel.casting.analysis.exact.regions import hull_arcs, pair_regions
from kernel.casting.analysis.exact.sphere import EXACT_TOLERANCES, ExactTolerances, deduplicate
from kernel.casting.analysis.visibility import DEFAULT_RESOLUTION, DirectionTester
from kernel.core.progress import Progress
from kernel.core.tolerances import TOLERANCES
from kernel.mesh.primitives import checked_mesh_arrays, face_normals

DEFAULT_MAX_FACES = 5000
"""Face count above which exact mode refuses: its pair count grows as m^2 and its arrangement up to m^4."""

_PAIR_CHUNK = 1 << 18
"""Pairs whose arcs are folded and pruned at once (memory: ~0.5 kB per pair in flight)."""

@dataclass(frozen=True)
class ExactArrangement:
    """The region boundaries of a mesh's potentially interacting pairs, and what was pruned.

    Attributes
    ----------
    face_count : int
    pairs : (p, 2) int
        The pairs the lemma leaves (of face_count (face_count - 1) / 2).
    regions : int
        Pairs with a region of positive area (the rest are arcs or points).
    arcs : int
        Hull arcs (one region per pair, the antipode implied).
    pieces : int
        Arc pieces after folding onto the half cube.
    hull_vertices : int
        Distinct canonical hull vertices.
    vertices : (h, 3) float
        The hull vertices kept as candidates.
    kept_pieces : int
        Pieces kept for the crossing sweep.
    """

    face_count: int
    pairs: np.ndarray
    regions: int
    arcs: int
    pieces: int
    hull_vertices: int
    vertices: np.ndarray
    kept_pieces: int
    _pieces: Pieces = field(repr=False)
    _index: tuple | None = field(repr=False)

    def crossings(self, tolerances: ExactTolerances = EXACT_TOLERANCES) -> tuple[np.ndarray, dict]:
        """Crossing candidates not among the vertices (k, 3), and the sweep's cost figures
        (grid size, pieces filed, pair tests, crossings before deduplication and pruning)."""
        points, cost = piece_crossings(self._pieces, tolerances, skip_ends=True)
        points = deduplicate(points, tolerances.merge)
        cost["distinct"] = len(points)
        if self._index is not None and len(points):
            points = points[~covered_points(points, self._index)]
        # A crossing can fall on another arc's end: keep only those not among the vertices.
        points = deduplicate(np.vstack([self.vertices, points]), tolerances.merge)[len(self.vertices) :]
        cost["kept"] = len(points)
        return points, cost

def exact_arrangement(
    vertices: np.ndarray,
    faces: np.ndarray,
    max_faces: int = DEFAULT_MAX_FACES,
    prune: bool = True,
    tolerances: ExactTolerances = EXACT_TOLERANCES,
    progress: Progress | None = None,
) -> ExactArrangement:
    """The inaccessibility regions of a mesh's potentially interacting pairs (§4.2), folded
    onto one half of the sphere; parameters as for :func:`exact_candidate_directions`."""
    vertices, faces = checked_mesh_arrays(vertices, faces)
    if max_faces < 1:
        raise ValueError(f"max_faces = {max_faces!r}: must be >= 1")
    if len(faces) > max_faces:
        raise ValueError(
            f"the mesh has {len(faces)} faces, more than max_faces = {max_faces}: exact mode is for parts "
            "with up to a few thousand faces (its pairs grow as faces^2, its arc crossings up to faces^4); "
            "decimate the mesh, use the approximate candidate directions, or raise max_faces"
        )
    stages = 4

    def report(stage: int, message: str) -> None:
        if progress is not None:
            progress(stage, stages, message)

    pairs = potentially_interacting_pairs(vertices, faces)
    report(1, f"lemma: {len(pairs)} of {len(faces) * (len(faces) - 1) // 2} face pairs may interact")
    hulls, counts = pair_regions(vertices, faces, pairs, TOLERANCES.distance, tolerances.angle, tolerances.pole)
    # Pairs without a region (vectors not in an open hemisphere) intersect or share an edge
    # geometrically: an invalid mesh, which mesh validation reports; here they bound nothing.
    index = None
    if prune and len(pairs):
        normals = face_normals(vertices, faces)
        polygons = noncastable_polygons(hulls, counts, normals[pairs[:, 0]], normals[pairs[:, 1]])
        index = polygon_index(polygons, tolerances.inside)
        report(2, f"regions of {len(pairs)} pairs, {len(polygons[0])} non-castable polygons indexed")
    else:
        report(2, f"regions of {len(pairs)} pairs")
    # Arcs in chunks of pairs: only the kept pieces and vertices stay in memory.
    arcs = pieces = 0
    kept_pieces, kept_vertices, hull_vertices = [], [], []
    for first in range(0, len(pairs), _PAIR_CHUNK):
        chunk = slice(first, first + _PAIR_CHUNK)
        starts, ends = hull_arcs(hulls[chunk], counts[chunk])
        folded = fold_arcs(starts, ends, tolerances)
        arcs, pieces = arcs + len(starts), pieces + len(folded)
        corners = deduplicate(hulls[chunk][np.arange(9)[None, :] < counts[chunk, None]], tolerances.merge)
        hull_vertices.append(corners)
        if index is not None:
            folded = folded.subset(~covered_pieces(folded.faces, folded.starts, folded.ends, index))
            corners = corners[~covered_points(corners, index)]
        kept_pieces.append(folded)
        kept_vertices.append(corners)
        report(3, f"{min(first + _PAIR_CHUNK, len(pairs))} of {len(pairs)} pairs: {arcs} arcs, {pieces} pieces")
    all_vertices = deduplicate(np.vstack(hull_vertices), tolerances.merge) if hull_vertices else np.zeros((0, 3))
    vertex_candidates = deduplicate(np.vstack(kept_vertices), tolerances.merge) if kept_vertices else np.zeros((0, 3))
    piece_candidates = Pieces.concatenate(kept_pieces)
    report(4, f"kept {len(vertex_candidates)} of {len(all_vertices)} hull vertices and {len(piece_candidates)} of {pieces} arc pieces")
    return ExactArrangement(
        face_count=len(faces),
        pairs=pairs,
        regions=int((counts >= 3).sum()),
        arcs=arcs,
        pieces=pieces,
        hull_vertices=len(all_vertices),
        vertices=vertex_candidates,
        kept_pieces=len(piece_candidates),
        _pieces=piece_candidates,
        _index=index,
    )


def exact_candidate_directions(
    vertices: np.ndarray,
    faces: np.ndarray,
    max_faces: int = DEFAULT_MAX_FACES,
    progress: Progress | None = None,
    prune: bool = True,
    tolerances: ExactTolerances = EXACT_TOLERANCES,
) -> np.ndarray:
    """The candidate directions of the convex hull intersection algorithm (§4.2), (k, 3).

    The vertices of the potentially interacting pairs' inaccessibility
    regions, then the crossings of their arcs, folded onto one half of the
    sphere by the arrangement's antipodal symmetry and deduplicated;
    canonical unit vectors (largest component positive), hull vertices
    first. If any direction is castable, one of these is (up to round-off).
    A part without interacting pairs (convex) has no region: every
    direction is castable and the three coordinate axes stand for all.

    With ``prune`` (the seed's §5 proposal), candidates and arc pieces lying
    strictly inside the union of the regions' parts where both facets are
    up-facets (or both down-facets) are left out: those directions are
    certainly not castable, and an arc piece inside them bounds no castable
    direction, so the guarantee is kept; it assumes a closed mesh (d and -d
    then are equally castable). Without pruning the crossings grow as m^4:
    a 192-face torus has 0.66M distinct crossings unpruned, 289 candidates pruned.

    The first call compiles the numba kernels (cached on disk afterwards);
    measured costs are in docs/notes/casting-analysis.md.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int, outward oriented
    max_faces : int, default 5000
        Larger meshes are refused.
    progress : callable, optional
        ``progress(done, total, message)``.
    prune : bool, default True
    tolerances : ExactTolerances

    Raises
    ------
    ValueError
        More than ``max_faces`` faces, malformed arrays, or an arrangement
        beyond ``MAX_PAIR_TESTS`` / ``MAX_CROSSINGS``.
    """
    found = exact_arrangement(vertices, faces, max_faces, prune, tolerances, progress)
    crossings, cost = found.crossings(tolerances)
    if progress is not None:
        progress(1, 1, f"{cost['pair_tests']} arc pairs tested, {len(crossings)} crossing candidates")
    if len(found.pairs) == 0:
        return np.eye(3)
    return np.vstack([found.vertices, crossings])


def exact_castable_directions(
    vertices: np.ndarray,
    faces: np.ndarray,
    resolution: int = DEFAULT_RESOLUTION,
    max_faces: int = DEFAULT_MAX_FACES,
    stop_at_first: bool = False,
    batch: int = 4096,
    progress: Progress | None = None,
    prune: bool = True,
    tolerances: ExactTolerances = EXACT_TOLERANCES,
) -> tuple[np.ndarray, np.ndarray]:
    """The exact candidates tested for castability with the visibility test of §3.1.

    The hull vertices are tested first, then the arc crossings (§4.2.1).
    A candidate on a region boundary is a direction where two up-facets'
    projections just touch (zero-area overlap); the raster test counts that
    as castable, because a pixel centre on an edge shared by two
    projections belongs to neither facet (``kernel.casting.analysis.visibility.INSET``). Like
    the seed's GPU test it can miss overlaps thinner than a pixel, so a
    verdict holds at ``resolution``.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int, outward oriented
    resolution : int, default 256
        Pixels of the visibility test along the projection's larger side.
    max_faces : int, default 5000
    stop_at_first : bool, default False
        Stop after the first batch holding a castable direction (the
        crossings are not computed if a hull vertex is castable); the result
        then holds only the tested candidates.
    batch : int, default 4096
        Directions per call of the visibility test (progress granularity).
    progress : callable, optional
        ``progress(done, total, message)``.
    prune, tolerances
        As for :func:`exact_candidate_directions`.

    Returns
    -------
    candidates : (k, 3) float
        Canonical unit directions, in the order tested.
    castable : (k,) bool
    """
    if batch < 1:
        raise ValueError(f"batch = {batch!r}: must be >= 1")
    found = exact_arrangement(vertices, faces, max_faces, prune, tolerances, progress)
    tester = DirectionTester(vertices, faces, resolution)
    tested: list[np.ndarray] = []
    verdicts: list[np.ndarray] = []

    def test(directions: np.ndarray, stage: str) -> bool:
        for first in range(0, len(directions), batch):
            chunk = directions[first : first + batch]
            tested.append(chunk)
            verdicts.append(tester.castable_directions(chunk))
            if progress is not None:
                progress(min(first + batch, len(directions)), len(directions), f"testing {stage}")
            if stop_at_first and verdicts[-1].any():
                return True
        return False

    if len(found.pairs) == 0:
        test(np.eye(3), "coordinate axes (no interacting pairs)")
    elif not test(found.vertices, "hull vertices"):
        test(found.crossings(tolerances)[0], "arc crossings")
    if not tested:
        return np.zeros((0, 3)), np.zeros(0, dtype=bool)
    return np.vstack(tested), np.concatenate(verdicts)
