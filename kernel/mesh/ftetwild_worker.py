"""fTetWild in a process of its own, so the caller can report progress while it runs.

pytetwild's extension holds the GIL for the whole meshing call (minutes on a
genus-12 boot), so no thread of the caller's can run meanwhile. The caller
(:func:`kernel.mesh.tetrahedra.tetrahedralize`) writes the surface and fTetWild's
settings to ``input.npz``, runs ``python -m kernel.mesh.ftetwild_worker input.npz
output.npz`` in a scratch directory (fTetWild writes debug meshes into the
working directory) and polls it. This module imports only numpy and
pytetwild (about 0.7 s), not the kernel.
"""

from __future__ import annotations

import sys

import numpy as np


def mesh_file(source: str, target: str) -> None:
    """Tetrahedralize the surface in ``source`` (npz: vertices, faces, edge_length, epsilon, simplify,
    threads) and write ``target`` (npz: vertices (n, 3) float64, tets (t, 4) int64)."""
    import pytetwild

    data = np.load(source)
    vertices, tets = pytetwild.tetrahedralize(
        data["vertices"],
        data["faces"].astype(np.int32),
        edge_length_abs=float(data["edge_length"]),
        epsilon=float(data["epsilon"]),
        simplify=bool(data["simplify"]),
        num_threads=int(data["threads"]),
        quiet=True,
    )
    np.savez(target, vertices=np.asarray(vertices, dtype=np.float64), tets=np.asarray(tets, dtype=np.int64))


if __name__ == "__main__":
    mesh_file(sys.argv[1], sys.argv[2])
