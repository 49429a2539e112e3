"""Demolding by translation: the interference volume along a removal path.

The proof that a mold opens (issue 5): move each half along its removal
direction in small steps until it is clear of the casting, and measure the
volume the two share at every step (manifold3d intersection). A removable
half shares nothing at any step (at most ``TOLERANCES.interference_volume``
of numerical sliver). The step must be small against the thinnest feature
that could pass between two samples; the default 0.5 mm is a quarter of the
default spout diameter and a fifth of the default key height, and the first
samples (0.01 and 0.1 mm) catch a part that locks as soon as it moves.
"""

from __future__ import annotations

from dataclasses import dataclass

import manifold3d
import numpy as np

from kernel.mold_box import Mold
from kernel.tolerances import TOLERANCES

FIRST_DISTANCES = (0.01, 0.1)
"""mm: the samples taken before the regular steps."""


@dataclass(frozen=True)
class DemoldingTrace:
    """Interference along a removal path.

    Attributes
    ----------
    direction : (3,) float
        Unit direction the moving part travels.
    distances : (k,) float, mm
        Travel at each sample, up to where the bounding boxes separate.
    interference : (k,) float, mm^3
        Volume shared by the moved part and the fixed one at each sample.
    """

    direction: np.ndarray
    distances: np.ndarray
    interference: np.ndarray

    @property
    def largest_interference(self) -> float:
        """mm^3: the largest shared volume on the path (0 when the parts start apart)."""
        return float(self.interference.max(initial=0.0))

    @property
    def clear(self) -> bool:
        """True when no sample shares more than ``TOLERANCES.interference_volume``."""
        return self.largest_interference <= TOLERANCES.interference_volume


def _boxes_apart(first: tuple, second: tuple) -> bool:
    return any(first[axis + 3] < second[axis] or second[axis + 3] < first[axis] for axis in range(3))


def demolding_trace(moving: manifold3d.Manifold, fixed: manifold3d.Manifold, direction, step: float = 0.5) -> DemoldingTrace:
    """Translate ``moving`` along ``direction`` until it clears ``fixed``'s bounding box.

    Parameters
    ----------
    moving, fixed : manifold3d.Manifold
        In their assembled positions.
    direction : (3,) float
        Travel direction (normalized here).
    step : float, mm
        Spacing of the samples after :data:`FIRST_DISTANCES`.
    """
    direction = np.asarray(direction, dtype=np.float64)
    direction = direction / np.linalg.norm(direction)
    fixed_box = fixed.bounding_box()
    distances, interference = [], []
    travel_limit = float(np.linalg.norm(np.subtract(fixed_box[3:], fixed_box[:3])) + np.linalg.norm(np.subtract(moving.bounding_box()[3:], moving.bounding_box()[:3])))
    schedule = list(FIRST_DISTANCES) + list(np.arange(step, travel_limit + step, step))
    for distance in schedule:
        moved = moving.translate(tuple(direction * distance))
        if _boxes_apart(moved.bounding_box(), fixed_box):
            break
        distances.append(distance)
        interference.append((moved ^ fixed).volume())
    return DemoldingTrace(direction, np.array(distances), np.array(interference))


def mold_demolding(mold: Mold, step: float = 0.5) -> dict[str, DemoldingTrace]:
    """The removal paths of a two-piece mold, each of which must be clear.

    Each half leaves the casting (cast and channels) along its removal
    direction, and each half leaves the other along its own direction (the
    keys release), whichever half the casting stays in.
    """
    d1, d2 = mold.state.direction_1, mold.state.direction_2
    return {
        "half_1_off_casting": demolding_trace(mold.half_1, mold.casting, d1, step),
        "half_2_off_casting": demolding_trace(mold.half_2, mold.casting, d2, step),
        "half_1_off_half_2": demolding_trace(mold.half_1, mold.half_2, d1, step),
        "half_2_off_half_1": demolding_trace(mold.half_2, mold.half_1, d2, step),
    }
