"""B-rep solids through build123d and OpenCascade: booleans, the BREP text
bridge to FreeCAD, tessellation, STEP/BREP/STL writing, CadQuery interop.
"""
