"""Where the ribs sit across the shell: standing on its top face, or centred on its mid-surface.

Seed ``003_f7a2dd4ed5d9d5f1`` ch. 3. The thesis extrudes every block "along
the triangle normal by h_i" (§3.4.1, Fig. 3.7), so the ribs *stand* on one
face of the shell (Fig. 3.14). Its beam model (3.5)/(3.6) integrates the
strain ``eps_t + z eps_b`` over ``z`` in ``[-h/2, h/2]`` about the beam's own
middle, which it joins to the shell's surface: for that model the ribs are
*centred* on the shell. The two agree for a rib alone; joined to a shell of
thickness ``h_s`` they differ:

- a rib that works in **bending** gains from standing: the shell becomes the
  flange of a T section, whose second moment is larger than the model's
  (the shelf, a plate in bending);
- a rib that works in **tension or compression** loses from standing: its
  centroid is ``(h_s + h) / 2`` off the shell's, so an in-plane force bends
  the pair and the rib carries less of it than the model assumes. On the
  100 x 50 mm plate loaded in its plane (:func:`kernel.samples.shells.cantilever_plate`,
  0.8 mm walls, fTetWild + scikit-fem, edge 1 mm), standing ribs are 4 %
  *less* stiff than the same material spread evenly over the shell
  (``c_eq / c = 0.96``); centred, 1 % more (1.01).

``"centered"`` ribs pass through the shell and reach ``h / 2`` beyond each
face: the same material outside the slab, ``w h`` per unit length, split
between the two faces. :func:`rib_placement` picks for ``"auto"`` by the
blocks' share of strain energy in tension (:func:`tension_share`): centred
when most of it is in tension or compression and there is a shell to centre
on. Standing ribs print flat on a bed; centred ones need the part printed on
its edge or supports under the back face, which is why the choice can be
forced.

Units: mm.
"""

from __future__ import annotations

import numpy as np

from kernel.reinforcement.beams import block_strains

PLACEMENTS = ("auto", "standing", "centered")
"""The values of ``placement``: pick by :func:`tension_share`, on the shell's top face, or across it."""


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
