"""Pictures a person reads: compiled rasterization, shaded z-buffer renders,
a pixel font, legends, colour bars and scale bars. Mesh-only.
"""
