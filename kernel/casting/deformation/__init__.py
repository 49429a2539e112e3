"""Making a shape castable (seed 000 §5): tetrahedra, volumetric ARAP with
injected rotations, pins, what deformation can't fix, and the job that
runs it from a mesh to a castable mesh.
"""
