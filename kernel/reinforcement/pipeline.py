"""The rib-layout pipeline of thesis 003 ch. 3 (§3.5, stages 1-3) on a :class:`ShellProblem`.

1. the stress-optimal cross-field (§3.6, :func:`kernel.reinforcement.cross_field.stress_cross_field`),
   solved at half the largest rib thickness as the thesis does (§3.6.2);
2. the field-aligned cell network with spacing ``H`` (§3.6.4,
   :func:`kernel.reinforcement.network.build.build_cell_network`);
3. the cell widths and thicknesses by the local-global iteration (§3.7,
   :func:`kernel.reinforcement.cells.optimize_cells`).

The fourth stage, the solids, is :mod:`kernel.reinforcement.brep` and :mod:`kernel.reinforcement.mesh`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from kernel.reinforcement.cells import CellDesign, optimize_cells
from kernel.reinforcement.cross_field import CrossField, stress_cross_field
from kernel.reinforcement.network.build import build_cell_network
from kernel.reinforcement.network.cell_network import CellNetwork
from kernel.reinforcement.problem import ShellProblem
from kernel.reinforcement.settings import CellSettings
from kernel.core.progress import Progress

STAGES = 3


@dataclass(frozen=True)
class Reinforcement:
    """The three stages' results and their times.

    Attributes
    ----------
    problem : ShellProblem
    cross_field : CrossField
    network : CellNetwork
    design : CellDesign
    seconds : dict[str, float]
        Wall time of "field", "network" and "cells".
    """

    problem: ShellProblem
    cross_field: CrossField
    network: CellNetwork
    design: CellDesign
    seconds: dict

    @property
    def total_seconds(self) -> float:
        """The pipeline's wall time, s."""
        return float(sum(self.seconds.values()))


def reinforce(problem: ShellProblem, settings: CellSettings | None = None,
              progress: Progress | None = None) -> Reinforcement:
    """Run the field, the network and the cell optimization on ``problem``.

    ``progress(done, total, message)`` is called after each stage and, during
    the cell optimization, after each iteration (done counts stages, 0..3).
    """
    report = progress or (lambda done, total, message: None)
    seconds = {}
    start = time.perf_counter()
    material = problem.material
    field = stress_cross_field(problem.vertices, problem.faces, problem.supports, problem.free_loads,
                               problem.max_thickness / 2.0, material.strain_bound)
    seconds["field"] = time.perf_counter() - start
    report(1, STAGES, f"field: {int(field.salient.sum())} of {len(field.salient)} faces salient")
    start = time.perf_counter()
    network = build_cell_network(problem.vertices, problem.faces, field.directions, problem.cell_size)
    seconds["network"] = time.perf_counter() - start
    report(2, STAGES, f"network: {len(network.triangles)} triangles")
    start = time.perf_counter()
    design = optimize_cells(problem, network, settings,
                            progress=lambda done, total, message: report(2, STAGES, f"cells {done}/{total}: {message}"))
    seconds["cells"] = time.perf_counter() - start
    report(3, STAGES, f"cells: volume {design.volume:.6g} mm^3, largest stress {design.max_stress_ratio:.4f} sigma_0")
    return Reinforcement(problem, field, network, design, seconds)
