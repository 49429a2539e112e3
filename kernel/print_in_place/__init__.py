"""Print-in-place joints (thesis 003 ch. 2): the parameters (light), the B-rep
solids, their clearance checks, placing and attaching them to parts, writing
them, and their OpenSCAD twins. The façade is :mod:`kernel.joints`.
"""
