"""Rib reinforcement of shells (thesis 003 ch. 3): the problem and its settings, the cross
field, the cell network, cell optimization, rib streams and their sections, and the B-rep
and mesh solids. The façade is :mod:`kernel.shell_ribs`.
"""
