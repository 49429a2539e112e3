"""Demolding by translation: what a half meets on its way out.

The proof that a mold opens (issues 5 and 20): each half moves along its
removal direction until its bounding box is clear of the casting's (and of
the other half's), and :mod:`kernel.casting.mold.sweep_proof` measures the volume it
sweeps on the whole way inside the fixed part: exact, with no step for a
thin feature to slip through. A removable half sweeps nothing (at most
``TOLERANCES.interference_volume``). The stepped proof of issue 5 (samples
at 0.01 and 0.1 mm, then regular steps, each an intersection) stays as the
cross-check the tests run (:func:`stepped_demolding`); its step is refused
(:func:`check_proof_step`) unless it is at most half the thinnest feature of
the mold and the cast, and large enough that the samples stay bounded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import manifold3d
import numpy as np

from kernel.casting.mold.box import Mold
from kernel.casting.mold.settings import MoldBox
from kernel.casting.mold.sweep_proof import removal_travel, swept_interference
from kernel.core.parameters import ParameterError, check_number, unit_vector
from kernel.core.tolerances import TOLERANCES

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
                             "(kernel.casting.mold.demolding.PROOF_MAXIMUM_SAMPLES); use a larger step")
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
    """Translate ``moving`` along ``direction`` until its bounding box is past
    ``fixed``'s (:func:`kernel.casting.mold.sweep_proof.removal_travel`; parts that start
    apart are followed until they have passed each other).

    Parameters
    ----------
    moving, fixed : manifold3d.Manifold
        In their assembled positions.
    direction : (3,) float
        Travel direction (normalized here; finite and non-zero).
    step : float, mm
        Spacing of the samples after :data:`FIRST_DISTANCES`; the path (the two
        bounding-box diagonals, or the travel if longer) must take between
        :data:`PROOF_MINIMUM_SAMPLES` and :data:`PROOF_MAXIMUM_SAMPLES` of them.

    Raises
    ------
    ParameterError
        A step that is not finite and > 0, or outside those sample counts.
    """
    direction = unit_vector(direction, "direction")
    travel = removal_travel(moving, fixed, direction)
    travel_limit = max(_diagonal(fixed) + _diagonal(moving), travel)
    step = _checked_trace_step(step, travel_limit)
    distances, interference = [], []
    schedule = list(FIRST_DISTANCES) + list(np.arange(step, travel_limit + step, step))
    for distance in schedule:
        if distance > travel:
            break
        distances.append(distance)
        interference.append((moving.translate(tuple(direction * distance)) ^ fixed).volume())
    return DemoldingTrace(direction, np.array(distances), np.array(interference))


@dataclass(frozen=True)
class RemovalProof:
    """What a part sweeps of a fixed one along its whole removal path.

    Attributes
    ----------
    direction : (3,) float
        Unit direction the moving part travels.
    travel : float, mm
        Length of the path, until the bounding boxes part.
    swept : float, mm^3
        Volume of the fixed part the moving one sweeps beyond its start pose
        (:func:`kernel.casting.mold.sweep_proof.swept_interference`).
    unswept : float, mm^3
        Bound on the prisms too thin to sweep (faces along the path).
    """

    direction: np.ndarray
    travel: float
    swept: float
    unswept: float

    @property
    def largest_interference(self) -> float:
        """mm^3: an upper bound on the volume shared in any pose of the path
        (beyond the assembled pose's, which is none for a built mold)."""
        return self.swept + self.unswept

    @property
    def clear(self) -> bool:
        """True when that bound is at most ``TOLERANCES.interference_volume``."""
        return self.largest_interference <= TOLERANCES.interference_volume

    @property
    def distances(self) -> np.ndarray:
        """(2,) mm: the ends of the proven travel, 0 and :attr:`travel` (the
        stepped trace's samples, for readers of :class:`DemoldingTrace`)."""
        return np.array([0.0, self.travel])


def removal_proof(moving: manifold3d.Manifold, fixed: manifold3d.Manifold, direction) -> RemovalProof:
    """The continuous proof that ``moving`` leaves ``fixed`` along ``direction``
    (3,) (normalized here; finite and non-zero); both in their assembled poses."""
    direction = unit_vector(direction, "direction")
    swept = swept_interference(moving, fixed, direction)
    return RemovalProof(direction, swept.travel, swept.swept, swept.unswept)


def _removal_paths(mold: Mold) -> dict[str, tuple]:
    """(moving, fixed, direction) of each path, by name: each half leaves the
    casting (cast and channels) and the other half (the keys release) along
    its own removal direction, whichever half the casting stays in."""
    d1, d2 = mold.state.direction_1, mold.state.direction_2
    return {
        "half_1_off_casting": (mold.half_1, mold.casting, d1),
        "half_2_off_casting": (mold.half_2, mold.casting, d2),
        "half_1_off_half_2": (mold.half_1, mold.half_2, d1),
        "half_2_off_half_1": (mold.half_2, mold.half_1, d2),
    }


def _checked_mold_step(mold: Mold, step) -> float:
    factor = 1.0 + mold.box.shrinkage / 100.0
    cast_diagonal = float(np.linalg.norm(np.ptp(mold.state.vertices, axis=0))) / factor
    return check_proof_step(step, mold.box, cast_diagonal)


def mold_demolding(mold: Mold) -> dict[str, RemovalProof]:
    """The continuous removal proofs of a two-piece mold (:func:`_removal_paths`),
    each of which must be clear. It has no step: :func:`stepped_demolding` is
    the sampled cross-check."""
    return {name: removal_proof(*path) for name, path in _removal_paths(mold).items()}


def stepped_demolding(mold: Mold, step: float = 0.5) -> dict[str, DemoldingTrace]:
    """The stepped proof of the same paths, the cross-check of :func:`mold_demolding`:
    ``step`` (mm) is checked by :func:`check_proof_step` against the mold's
    features and its cast first, so no step makes the proof vacuous."""
    step = _checked_mold_step(mold, step)
    return {name: demolding_trace(moving, fixed, direction, step) for name, (moving, fixed, direction) in _removal_paths(mold).items()}
