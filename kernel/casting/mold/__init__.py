"""Two-piece molds: the block split at the cut plane with spout, vents,
slits and keys; the proof that each half comes off; every cavity poured;
pour boxes for silicone; writing a mold.
"""
