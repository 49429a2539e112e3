"""Rib reinforcement of shells (thesis 003 ch. 3): the problem, the cross
field, the cell network, cell optimization, rib streams, and the B-rep
and mesh solids. The façade is :mod:`kernel.shell_ribs`.
"""
