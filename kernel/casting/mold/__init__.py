"""Two-piece molds: the block split at the cut plane with spout, vents,
slits and keys; the proof that each half comes off; every cavity poured;
pour boxes for silicone; writing a mold; :func:`pipeline.make_mold`, the
chain from a mesh to a proven mold. The settings (``settings``, ``keys``,
``file_names``) import no geometry library.
"""
