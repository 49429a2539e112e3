"""Casting (seed 000 and 002): analysis of castability, deformation until a
shape can be cast, and two-piece molds with their demolding proof.
Mesh-only: no module here imports OpenCascade. The façade is
:mod:`kernel.mold_box`.
"""
