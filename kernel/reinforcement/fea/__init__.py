"""Independent finite-element checks of reinforced shells (thesis 003
Table 3.2): the solid FEA, the plain shell of equal weight, the measure.
"""
