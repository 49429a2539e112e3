"""The kernel's foundations, used by every capability: errors, tolerances,
validated parameters, limits on a request, optional extras, progress, safe file writing.
Nothing here imports a geometry library.
"""
