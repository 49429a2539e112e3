"""Castability analysis: the visibility test of a direction (seed 002), the
exact candidate directions (the ``exact`` package, seed 002 §4.2), the energy
of a mold state (seed 000 eq. 2), the optimal plane search, and the report a
mold maker reads.
"""
