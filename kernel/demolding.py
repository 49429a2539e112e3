"""Demolding by translation: the interference volume along a removal path.

The proof that a mold opens (issue 5): move each half along its removal
direction in small steps until it is clear of the casting, and measure the
volume the two share at every step (manifold3d intersection). A removable
half shares nothing at any step (at most ``TOLERANCES.interference_volume``
of numerical sliver). Two solids that cross share volume over a travel at
least as long as the thinner of them is thick along the path, so a step of
at most half the thinnest feature can't pass one between two samples: the
step is refused (:func:`check_proof_step`) unless it is that small against
the mold's features and the cast, and large enough that the samples stay
bounded. The first samples (0.01 and 0.1 mm) catch a part that locks as
soon as it moves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import manifold3d
import numpy as np

from kernel.mold_box import Mold, MoldBox
from kernel.parameters import ParameterError, check_number, unit_vector
from kernel.tolerances import TOLERANCES

FIRST_DISTANCES = (0.01, 0.1)
"""mm: the samples taken before the regular steps."""

PROOF_STEP_FEATURE_SHARE = 0.5
"""The step is at most this share of the thinnest mold feature (:func:`proof_features`):
two solids that cross share volume over a travel of at least the thinner one's
thickness, so half of it leaves two samples inside every crossing."""

PROOF_MINIMUM_SAMPLES = 8
"""The regular samples across the cast: the step is at most the cast's diagonal
over this, so a large step can't leave the proof two samples (``--proof-step
100`` reported a clear proof after 0.01 and 0.1 mm)."""

PROOF_MAXIMUM_SAMPLES = 20_000
"""Samples on one removal path (its travel over the step), each a manifold3d
intersection of a half with the casting: a step this fine is work without end
(``--proof-step 1e-9``), not a stronger proof."""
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


def proof_features(box: MoldBox) -> dict[str, float]:
    """mm: the thinnest features of a mold of ``box``, by name, that a removal path
    must not step over: the key bumps and the walls around their sockets, the
    spout (and vents), the slits and the walls between cavities."""
    features = {"wall": box.wall, "spout diameter": 2 * box.spout_radius}
    if box.keys:
        features |= {"key_height": box.key_height, "key_wall": box.key_wall}
    if box.vents:
        features["vent diameter"] = 2 * box.vent_radius
    if box.slits:
        features["slit_width"] = box.slit_width
    if box.columns * box.rows > 1:
        features["cavity_wall"] = box.cavity_wall
    return features


def proof_travel(box: MoldBox, cast_diagonal: float) -> float:
    """mm: an upper bound on the travel of a removal path of a mold of ``box``:
    twice the diagonal of its largest block (cavities of ``cast_diagonal`` mm,
    grown by shrinkage, on their grid, inside the wall)."""
    grown = cast_diagonal * (1.0 + max(box.shrinkage, 0.0) / 100.0)
    across = box.columns * grown + (box.columns - 1) * box.cavity_wall + 2 * box.wall
    up = box.rows * grown + (box.rows - 1) * box.cavity_wall + 2 * box.wall
    return 2.0 * math.sqrt(across**2 + up**2 + (grown + 2 * box.wall) ** 2)


def check_proof_step(step, box: MoldBox, cast_diagonal: float) -> float:
    """The demolding proof's step (mm) as a float, or :class:`ParameterError`
    (named ``proof_step``) unless it is finite, > 0, at most
    :data:`PROOF_STEP_FEATURE_SHARE` of the thinnest feature, at most the cast's
    diagonal over :data:`PROOF_MINIMUM_SAMPLES`, and gives at most
    :data:`PROOF_MAXIMUM_SAMPLES` samples on the longest path.

    Parameters
    ----------
    step : float, mm
    box : MoldBox
    cast_diagonal : float, mm
        Bounding-box diagonal of the cast (before shrinkage).
    """
    number = check_number("proof_step", step)
    if number <= 0:
        raise ParameterError("proof_step", step, "must be > 0 mm (a step of 0 never moves the half); the default is 0.5")
    name, thinnest = min(proof_features(box).items(), key=lambda item: item[1])
    largest = min(PROOF_STEP_FEATURE_SHARE * thinnest, cast_diagonal / PROOF_MINIMUM_SAMPLES)
    if number > largest:
        reason = (f"half the thinnest feature the proof must see ({name} = {thinnest:.4g} mm)"
                  if largest < cast_diagonal / PROOF_MINIMUM_SAMPLES else
                  f"the cast's diagonal ({cast_diagonal:.4g} mm) over {PROOF_MINIMUM_SAMPLES} samples")
        raise ParameterError("proof_step", step, f"must be <= {largest:.4g} mm, {reason}: a larger step can pass a "
                             f"locked half between two samples and report a clear proof; use --proof-step {largest:.3g} or less")
    travel = proof_travel(box, cast_diagonal)
    smallest = travel / PROOF_MAXIMUM_SAMPLES
    if number < smallest:
        raise ParameterError("proof_step", step, f"must be >= {smallest:.3g} mm: removal paths up to {travel:.4g} mm "
                             f"long would take more than {PROOF_MAXIMUM_SAMPLES:,} samples "
                             "(kernel.demolding.PROOF_MAXIMUM_SAMPLES); use a larger step")
    return number


def _checked_trace_step(step, travel: float) -> float:
    """``step`` (mm) unless it is not finite and > 0, or gives a path of ``travel`` mm
    fewer than :data:`PROOF_MINIMUM_SAMPLES` or more than :data:`PROOF_MAXIMUM_SAMPLES` samples."""
    number = check_number("step", step)
    if number <= 0:
        raise ParameterError("step", step, "must be > 0 mm")
    if not travel / PROOF_MAXIMUM_SAMPLES <= number <= travel / PROOF_MINIMUM_SAMPLES:
        raise ParameterError("step", step, f"must be between {travel / PROOF_MAXIMUM_SAMPLES:.3g} and "
                             f"{travel / PROOF_MINIMUM_SAMPLES:.4g} mm: the path of {travel:.4g} mm needs "
                             f"{PROOF_MINIMUM_SAMPLES} to {PROOF_MAXIMUM_SAMPLES:,} samples")
    return number


def _diagonal(solid: manifold3d.Manifold) -> float:
    box = solid.bounding_box()
    return float(np.linalg.norm(np.subtract(box[3:], box[:3])))


def demolding_trace(moving: manifold3d.Manifold, fixed: manifold3d.Manifold, direction, step: float = 0.5) -> DemoldingTrace:
    """Translate ``moving`` along ``direction`` until it clears ``fixed``'s bounding box.

    Parameters
    ----------
    moving, fixed : manifold3d.Manifold
        In their assembled positions.
    direction : (3,) float
        Travel direction (normalized here; finite and non-zero).
    step : float, mm
        Spacing of the samples after :data:`FIRST_DISTANCES`; the path (the two
        bounding-box diagonals) must take between :data:`PROOF_MINIMUM_SAMPLES`
        and :data:`PROOF_MAXIMUM_SAMPLES` of them.

    Raises
    ------
    ParameterError
        A step that is not finite and > 0, or outside those sample counts.
    """
    direction = unit_vector(direction, "direction")
    fixed_box = fixed.bounding_box()
    travel_limit = _diagonal(fixed) + _diagonal(moving)
    step = _checked_trace_step(step, travel_limit)
    distances, interference = [], []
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
    keys release), whichever half the casting stays in. ``step`` (mm) is
    checked by :func:`check_proof_step` against the mold's features and its
    cast first, so no step makes the proof vacuous.
    """
    factor = 1.0 + mold.box.shrinkage / 100.0
    cast_diagonal = float(np.linalg.norm(np.ptp(mold.state.vertices, axis=0))) / factor
    step = check_proof_step(step, mold.box, cast_diagonal)
    d1, d2 = mold.state.direction_1, mold.state.direction_2
    return {
        "half_1_off_casting": demolding_trace(mold.half_1, mold.casting, d1, step),
        "half_2_off_casting": demolding_trace(mold.half_2, mold.casting, d2, step),
        "half_1_off_half_2": demolding_trace(mold.half_1, mold.half_2, d1, step),
        "half_2_off_half_1": demolding_trace(mold.half_2, mold.half_1, d2, step),
    }
