"""The ``fabkernel`` command line: the parser, one handler per command, the
file rules checked before any work, and what it prints. The parser
imports no geometry library; each handler imports what it runs.
"""
