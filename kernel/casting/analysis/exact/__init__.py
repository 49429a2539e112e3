"""Exact candidate parting directions: the convex hull intersection algorithm (seed 002 §4.2).

Implements seed ``002_4e287786d706f45e`` §4.2-§4.2.1, one stage per module:
:mod:`.lemma` (the face pairs that may interact), :mod:`.regions` (each pair's
inaccessibility region, a spherical convex hull), :mod:`.arrangement` (the
regions' arcs folded onto the half cube, and their crossings), :mod:`.pruning`
(directions certainly not castable, left out) and :mod:`.candidates` (the
pipeline, and the candidates tested for castability); :mod:`.sphere` holds
their shared geometry of directions and tolerances. Castability changes only
where a direction crosses a region's boundary, so the vertices of the
arrangement include a castable direction whenever one exists. Directions are
unit vectors in the canonical half: the component of largest magnitude is
positive (d and -d test the same two-part mold).
"""
