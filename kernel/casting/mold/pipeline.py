"""From a closed mesh to a proven two-piece mold: search, build, proof.

:func:`make_mold` is the one chain the command line, the demo, the workbench
and the benchmark run: the optimal state (:func:`kernel.casting.analysis.search.best_state`,
after snapping the vertices within rounding of a given plane onto it), the mold
(:func:`kernel.casting.mold.box.build_mold`), and the continuous demolding proof
(:func:`kernel.casting.mold.demolding.mold_demolding`), whose failure is an
error: a :class:`ProvenMold` always opens. One progress bar spans the three
stages (:func:`kernel.core.progress.stage`); the search takes most of it when
the plane is searched.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kernel.casting.analysis.castability import CastState, snap_to_plane
from kernel.casting.analysis.search import SearchResult, best_state
from kernel.casting.mold.box import Mold, build_mold
from kernel.casting.mold.demolding import RemovalProof, mold_demolding
from kernel.casting.mold.settings import MoldBox
from kernel.core.errors import GeometryError
from kernel.core.progress import Progress, stage

PROGRESS_TOTAL = 100
"""The combined progress of :func:`make_mold` runs from 0 to this."""

SEARCHED_SHARES = (0.7, 0.1, 0.2)
"""Shares of the bar (search, build, proof) when the plane is searched: the search
is most of the work (docs/notes/casting-mold.md)."""

GIVEN_SHARES = (0.0, 0.8, 0.2)
"""Shares (search, build, proof) when the plane or the state is given: the
directions' search is short, and a given state needs none."""


class DemoldingError(GeometryError):
    """The demolding proof of a built mold found interference.

    Attributes
    ----------
    traces : dict of str to RemovalProof
        Every path's proof by name (:func:`kernel.casting.mold.demolding.mold_demolding`).
    locked : list of str
        The paths that are not clear.
    worst : float, mm^3
        The largest interference of a locked path.
    """

    def __init__(self, traces: dict[str, RemovalProof]):
        self.traces = traces
        self.locked = [name for name, trace in traces.items() if not trace.clear]
        self.worst = max(traces[name].largest_interference for name in self.locked)
        super().__init__(f"the demolding proof failed ({', '.join(self.locked)}: up to {self.worst:.3g} mm^3 of interference); "
                         "no mold written")


@dataclass(frozen=True)
class ProvenMold:
    """A mold whose demolding proof is clear.

    Attributes
    ----------
    mold : Mold
        Both halves (mm), the state they were built for and every feature.
    traces : dict of str to RemovalProof
        The continuous proof of each removal path by name (``"half_1_off_casting"``,
        ...; :func:`kernel.casting.mold.demolding.mold_demolding`), all clear: each
        swept at most ``TOLERANCES.interference_volume`` mm^3.
    search : SearchResult or None
        The searched state with its energy (mm^2) and violating area; None when
        the state was given.
    snapped : int
        Vertices moved onto the given plane before the search (within
        :data:`kernel.casting.analysis.castability.PLANE_SNAP_RATIO` of the largest
        coordinate); 0 without a plane.
    """

    mold: Mold
    traces: dict[str, RemovalProof]
    search: SearchResult | None
    snapped: int


def make_mold(
    vertices,
    faces,
    box: MoldBox | None = None,
    *,
    plane: tuple[float, float, float, float] | None = None,
    state: CastState | None = None,
    up=None,
    spout_at=None,
    seed: int = 0,
    progress: Progress | None = None,
) -> ProvenMold:
    """Search the cast's state, build its two-piece mold and prove that it opens.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int
        A closed, outward-oriented surface. Ignored when ``state`` is given
        (the state holds its mesh).
    box : MoldBox, optional
        The mold's parameters; default :class:`MoldBox`.
    plane : (4,) float, optional
        Cut plane ``(nx, ny, nz, offset)``, ``n.x = offset`` (mm): vertices
        within rounding of it are snapped onto it, and only the removal
        directions are searched. Default: the globally optimal plane.
    state : CastState, optional
        The state to mold as it is (no search); not with ``plane``.
    up : (3,) float, optional
        Pour direction (projected on the plane); default
        :func:`kernel.casting.mold.frame.default_up`.
    spout_at : (3,) float, optional
        Point (mm) near which the spout leaves the parting line.
    seed : int
        Seed of the plane search's sampling (:func:`kernel.casting.analysis.search.optimal_plane`).
    progress : callable, optional
        ``progress(done, total, message)`` with total :data:`PROGRESS_TOTAL`.

    Raises
    ------
    ValueError
        Both ``state`` and ``plane`` are given (before any work).
    NotCastableError, ParameterError
        From :func:`kernel.casting.mold.box.build_mold`: the state is not
        castable, or the features don't fit.
    GeometryError
        A boolean failed or a cavity is sealed (from the build), or
        (:class:`DemoldingError`) the demolding proof failed: the locked paths
        and their interference, mm^3.
    """
    if state is not None and plane is not None:
        raise ValueError("make_mold: state and plane both given; the state holds its plane, so give one of them")
    search_share, build_share, _ = GIVEN_SHARES if state is not None or plane is not None else SEARCHED_SHARES
    build_end = search_share + build_share
    snapped, search = 0, None
    if state is None:
        vertices = np.asarray(vertices, dtype=np.float64)
        if plane is not None:
            vertices, snapped = snap_to_plane(vertices, plane[:3], plane[3])
        stage(progress, 0.0, 0.0, PROGRESS_TOTAL)(0, 1, "finding the cut plane")
        search = best_state(vertices, faces, plane, progress=stage(progress, 0.0, search_share, PROGRESS_TOTAL), seed=seed)
        state = search.state
    mold = build_mold(state, box, up=up, spout_at=spout_at, progress=stage(progress, search_share, build_end, PROGRESS_TOTAL))
    stage(progress, build_end, 1.0, PROGRESS_TOTAL)(0, 1, "demolding proof")
    traces = mold_demolding(mold)
    check_clear(traces)
    stage(progress, 1.0, 1.0, PROGRESS_TOTAL)(1, 1, "done")
    return ProvenMold(mold, traces, search, snapped)


def check_clear(traces: dict[str, RemovalProof]) -> None:
    """Raise :class:`DemoldingError` naming the locked paths and their worst interference (mm^3), if any."""
    if any(not trace.clear for trace in traces.values()):
        raise DemoldingError(traces)
