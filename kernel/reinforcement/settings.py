"""The settings of a rib reinforcement that a command line or task panel offers before any work.

The material, the local-global iteration's settings, the rib placements, the
printable wall and the solid formats are read by ``fabkernel ribs --help`` and
the FreeCAD feature's defaults. They live here, apart from the stages that use
them, so reading them imports only the standard library and numpy: no scipy,
trimesh or OpenCascade.

Units: mm, MPa.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Material:
    """An isotropic material for the beam model.

    Attributes
    ----------
    youngs_modulus : float, MPa
    allowed_stress : float, MPa
        The bound ``sigma_0`` on every block's largest stress (3.6).
    """

    youngs_modulus: float = 3500.0
    allowed_stress: float = 40.0

    def __post_init__(self):
        for name in ("youngs_modulus", "allowed_stress"):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0:
                raise ValueError(f"{name} must be a positive number of MPa, got {value!r}")

    @property
    def strain_bound(self) -> float:
        """``epsilon_0 = sigma_0 / E``, the strain bound of the field problem (3.10)."""
        return self.allowed_stress / self.youngs_modulus


PLA = Material(youngs_modulus=3500.0, allowed_stress=40.0)
"""Printed PLA, with the allowed stress at about two thirds of its tensile strength."""


@dataclass(frozen=True)
class CellSettings:
    """Settings of the local-global iteration (:mod:`kernel.reinforcement.cells`).

    Attributes
    ----------
    iterations : int
        Largest number of local-global iterations (Table 3.1: 29-100).
    step : float
        Share of the way to the local optimum taken per iteration, in (0, 1]
        (Table 3.1's step size: 0.2-0.5).
    tolerance : float
        The iteration stops when the volume changes by less than this share.
    min_width : float
        Smallest block width as a share of the triangle height over its side:
        a trace of every network edge stays, so the stiffness never loses a
        load path (the thesis keeps "a minimal width/thickness beam").
    repair_rounds : int
        Largest number of global solves in the stress repair.
    stream_coherence : float
        A cell may take a stored candidate up to this share heavier than its
        best, to match the widths along its streams (0 keeps the best). Off
        by default: the stress repair undoes the gain (figures in
        ``docs/notes/reinforcement.md``); the solids interpolate widths along
        each stream anyway (§3.7 Inflation).
    plastic_start : bool
        Run the iteration from the plastic design as well as from the
        uniform start, and keep the better design (the cells module's
        docstring); the uniform start alone when off or when the plastic
        program has no solution (the cells cannot hold the critical widths at
        ``h_max``). Volumes and costs of both starts are in
        ``docs/notes/reinforcement.md``.
    """

    iterations: int = 20
    step: float = 0.5
    tolerance: float = 1e-3
    min_width: float = 1e-3
    repair_rounds: int = 100
    stream_coherence: float = 0.0
    plastic_start: bool = True

    def __post_init__(self):
        if self.iterations < 1:
            raise ValueError(f"iterations must be >= 1, got {self.iterations!r}")
        if not 0 < self.step <= 1:
            raise ValueError(f"step must be in (0, 1], got {self.step!r}")
        if not self.stream_coherence >= 0:
            raise ValueError(f"stream_coherence must be >= 0, got {self.stream_coherence!r}")
        if not 0 <= self.min_width < 1.0 / 3.0:
            raise ValueError(f"min_width must be in [0, 1/3), got {self.min_width!r}")


PLACEMENTS = ("auto", "standing", "centered")
"""The values of ``placement``: pick by :func:`kernel.reinforcement.placement.tension_share`, on the shell's
top face, or across it."""

PRINTABLE_WALL = 0.4
"""mm: the ``min_feature`` of the tools that write files (``fabkernel ribs``, the FreeCAD
feature, the demo): one line of a 0.4 mm nozzle. The kernel's functions default to 0, the
design as optimized, whose 5 um traces no printer makes."""

SOLID_SUFFIXES = (".step", ".stp", ".stl", ".3mf")
"""The solid formats :func:`kernel.reinforcement.output.write_reinforcement` writes: the B-rep to STEP, the mesh
to STL and 3MF."""
