"""Print-in-place joints (thesis 001): the hinge, ball-and-socket and slider
solids, their clearance checks, placing and attaching them to parts,
writing them, and their OpenSCAD twins. The façade is :mod:`kernel.joints`.
"""
