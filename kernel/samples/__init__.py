"""Built-in sample shapes, generated at run time: the castable figurine and
the rib problems of the thesis figures. No mesh ships with fabkernel.
"""
