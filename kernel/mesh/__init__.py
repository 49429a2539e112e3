"""Triangle and tetrahedral meshes: primitives on (V, F) arrays, reading and repair,
manifold3d solids, self-intersection, distances, plane cuts, hole filling, fTetWild
meshing. No module here imports OpenCascade or a package above the mesh layer.
"""
