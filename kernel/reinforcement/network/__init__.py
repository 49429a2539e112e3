"""The quad-dominant cell network of thesis 003 ch. 3 (§3.6.4, §3.4.1, §3.7) on a shell, along a cross-field.

The thesis uses mixed-integer quadrangulation, which needs a cut graph, a
mixed-integer solve and a robust iso-line extraction, and whose rounding
failures fold cells. This package builds the network from two families of
evenly spaced streamlines instead, intersected into a planar graph: conforming
by construction (a line ending on another makes a T-junction vertex shared by
all cells around it), aligned exactly along the lines, spacing within
[seed, 1 + seed] H, irregular cells where lines stop. The stages, in order:
:mod:`.surface` (input, frames, singularities), :mod:`.tracing` (with the
compiled :mod:`.walking`), :mod:`.graph`, :mod:`.cells` (collapses, hubs,
triangles) and :mod:`.streams`; :mod:`.build` runs them and
:mod:`.cell_network` holds the settings and the result.
"""
