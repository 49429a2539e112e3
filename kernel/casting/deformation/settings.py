"""Settings of the castability deformation: a light, validated dataclass.

:class:`DeformSettings` holds the knobs of :func:`kernel.casting.deformation.deform.make_castable`
(seed 000 Table C.2, Algorithm 1). It lives apart from the solver so that the
command line and the workbench can read its defaults without importing
scipy or numba: this module imports the core only.
"""

from __future__ import annotations

from dataclasses import dataclass

from kernel.core.limits import MAXIMUM_DEFORM_RUNS
from kernel.core.parameters import require


@dataclass(frozen=True)
class DeformSettings:
    """Settings of the castability deformation (defaults after seed 000 Table C.2).

    Attributes
    ----------
    smoothing_strength : float
        gamma of eq. (8), 0..1 (Table C.2: 0.01-0.2).
    smoothing_iterations : int
        Blending passes (Table C.2: 1-5).
    overshoot : float
        Injected rotations turn a face to N.d = this (a cosine, 0..1): the
        elastic give-back of its neighbours then still leaves it near 0.
    iterations_per_run : int
        Most local-global iterations of one ARAP run.
    run_progress : float
        A run ends when an iteration lowers the ARAP energy by less than
        this share of it.
    max_runs : int
        Budget of elastoplastic runs.
    stall_runs : int
        The loop has stalled when this many runs in a row lowered the
        castability energy by less than 1 %.
    tolerance : float
        tau of the post-processing (App. C: 0.02).
    postprocess_iterations : int
        L-BFGS iterations per post-processing round.
    optimize_directions : bool
        Re-optimize the removal directions between runs (Algorithm 1, line
        50); off, they stay as given (seed 000 Fig. 8 holds them normal to
        the plane).
    """

    smoothing_strength: float = 0.1
    smoothing_iterations: int = 2
    overshoot: float = 0.05
    iterations_per_run: int = 20
    run_progress: float = 1e-3
    max_runs: int = 200
    stall_runs: int = 12
    tolerance: float = 0.02
    postprocess_iterations: int = 300
    optimize_directions: bool = True

    def __post_init__(self) -> None:
        require(0.0 <= self.smoothing_strength <= 1.0, "smoothing_strength", self.smoothing_strength, "must be in [0, 1]")
        require(0.0 <= self.overshoot < 1.0, "overshoot", self.overshoot, "must be in [0, 1)")
        require(0.0 <= self.tolerance < 1.0, "tolerance", self.tolerance, "must be in [0, 1)")
        for name in ("smoothing_iterations", "iterations_per_run", "max_runs", "stall_runs", "postprocess_iterations"):
            value = getattr(self, name)
            require(isinstance(value, int) and value >= 1, name, value, "must be a whole number >= 1")
        require(self.max_runs <= MAXIMUM_DEFORM_RUNS, "max_runs", self.max_runs,
                f"must be <= {MAXIMUM_DEFORM_RUNS:,} (kernel.core.limits.MAXIMUM_DEFORM_RUNS); a shape that is not castable "
                "by then needs pins, face weights or another plane, not more runs")
