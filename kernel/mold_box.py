"""Two-piece molds (seeds 000 and 002): the façade of :mod:`kernel.casting`.

Analysis (castability energy, undercuts, the optimal cut plane and removal
directions), making a shape castable by volumetric ARAP, :class:`MoldBox` and
:func:`make_mold`, which searches the state, builds the mold and proves that
both halves come off (a :class:`ProvenMold`), the proof itself, writing a mold,
and pour boxes for silicone molds. Scripts, the command line and the workbench
import from here; the internals never do.
"""

from __future__ import annotations

from kernel.casting.analysis.castability import CastState, castability_energy, is_castable, snap_to_plane
from kernel.casting.analysis.report import analyze, write_pictures
from kernel.casting.analysis.search import SearchResult, best_state, optimal_directions, optimal_plane
from kernel.casting.deformation.deform import ImpossibleCastError
from kernel.casting.deformation.job import CastableJob, deform_to_castable, write_displacement_picture
from kernel.casting.deformation.pins import suggested_pins
from kernel.casting.deformation.settings import DeformSettings
from kernel.casting.mold.box import Mold, NotCastableError, build_mold
from kernel.casting.mold.demolding import RemovalProof, mold_demolding
from kernel.casting.mold.file_names import mold_files
from kernel.casting.mold.output import mold_report, write_mold
from kernel.casting.mold.pipeline import DemoldingError, ProvenMold, make_mold
from kernel.casting.mold.pour_box import PourBox, pour_box, separation_traces
from kernel.casting.mold.settings import MoldBox, PourBoxSettings

__all__ = [
    "CastState",
    "CastableJob",
    "DeformSettings",
    "DemoldingError",
    "ImpossibleCastError",
    "Mold",
    "MoldBox",
    "NotCastableError",
    "PourBox",
    "PourBoxSettings",
    "ProvenMold",
    "RemovalProof",
    "SearchResult",
    "analyze",
    "best_state",
    "build_mold",
    "castability_energy",
    "deform_to_castable",
    "is_castable",
    "make_mold",
    "mold_demolding",
    "mold_files",
    "mold_report",
    "optimal_directions",
    "optimal_plane",
    "pour_box",
    "separation_traces",
    "snap_to_plane",
    "suggested_pins",
    "write_displacement_picture",
    "write_mold",
    "write_pictures",
]
