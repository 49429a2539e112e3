"""Where the ribs sit across the shell: standing on its top face, or centred on its mid-surface (thesis 003 ch. 3).

The thesis extrudes every block along the triangle normal (§3.4.1), so its
ribs *stand* on one face; its beam model (3.5)/(3.6) integrates the strain
about the beam's own middle, as if they were *centred*. Joined to a shell
they differ: a rib in bending gains from standing (the shell becomes the
flange of a T section), a rib in tension or compression loses (its eccentric
centroid bends the pair). :func:`rib_placement` picks for ``"auto"`` by the
blocks' share of strain energy in tension (:func:`tension_share`): centred
when most of it is in tension or compression and there is a shell. Centred
ribs reach ``h / 2`` beyond each face, the same material outside the slab.
Standing ribs print flat on a bed, which is why the choice can be forced.
Measurements: ``docs/notes/reinforcement.md``.

Units: mm.
"""

from __future__ import annotations

import numpy as np

from kernel.reinforcement.beams import block_strains
from kernel.reinforcement.settings import PLACEMENTS

def tension_share(design) -> float:
    """The share of the blocks' beam energy (3.5) that is in tension or compression, in [0, 1].

    Per block of width ``w``, thickness ``h`` and length ``l`` under the
    design's final displacements, (3.5) stores ``w h l eps_t^2`` in tension and
    ``w h^3 l eps_b^2 / 6`` in bending (times ``E / 2``, which cancels). A
    design with no strain at all (no loads) counts as bending: 0.

    Parameters
    ----------
    design : kernel.reinforcement.cells.CellDesign
    """
    beams = design.beams
    tensile, bending = block_strains(beams, design.displacements)
    width, thickness = np.asarray(design.width, dtype=float), np.asarray(design.thickness, dtype=float)
    length = beams.edge_length[beams.block_edge]
    axial = np.sum(width * thickness * length * tensile ** 2)
    flexural = np.sum(width * thickness ** 3 * length * bending ** 2) / 6.0
    total = axial + flexural
    return float(axial / total) if total > 0 else 0.0


def rib_placement(design, shell_thickness: float, placement: str = "auto") -> str:
    """``"standing"`` or ``"centered"``: ``placement`` itself, or for ``"auto"`` the one the design suits.

    ``"auto"`` centres the ribs when there is a shell (``shell_thickness`` > 0,
    mm) and more than half of the blocks' energy is in tension
    (:func:`tension_share`); otherwise they stand on the shell.

    Raises
    ------
    ValueError
        On a ``placement`` not in :data:`PLACEMENTS`.
    """
    if placement not in PLACEMENTS:
        raise ValueError(f"placement: {placement!r}, must be one of {', '.join(PLACEMENTS)}")
    if placement != "auto":
        return placement
    return "centered" if shell_thickness > 0 and tension_share(design) > 0.5 else "standing"
