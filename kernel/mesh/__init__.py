"""Triangle and tetrahedral meshes: reading and repair, manifold3d solids,
self-intersection, distances, plane cuts, hole filling, fTetWild meshing.
No module here imports OpenCascade.
"""
