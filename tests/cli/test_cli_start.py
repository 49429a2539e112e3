"""The command line starts at once: its parser and every ``--help`` import no geometry library.

In a fresh interpreter, build the whole parser, run ``--help`` for the main
command and for every sub-command (``joint hinge`` and its siblings too),
then look at ``sys.modules``: none of the libraries that take seconds to
load may be there. No clock: what is imported is the measure.
"""

from __future__ import annotations

import json
import subprocess
import sys

GEOMETRY_LIBRARIES = ("build123d", "OCP", "sklearn", "scipy", "trimesh", "numba", "manifold3d")
"""What the handlers import and ``--help`` must not (each costs 0.3-7 s to import)."""

PROBE = f"""
import argparse, contextlib, io, json, sys
from kernel.cli.app import build_parser, main

def commands(parser, prefix=()):
    yield prefix
    for action in parser._actions:  # argparse has no public walk of its sub-commands
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from commands(sub, prefix + (name,))

helped, statuses = [], set()
for command in commands(build_parser()):
    with contextlib.redirect_stdout(io.StringIO()) as out:
        try:
            main([*command, "--help"])
        except SystemExit as done:
            statuses.add(done.code)
    assert "usage: fabkernel" in out.getvalue(), command
    helped.append(" ".join(command))
print(json.dumps({{"helped": helped, "statuses": sorted(statuses),
                   "loaded": [name for name in {GEOMETRY_LIBRARIES!r} if name in sys.modules]}}))
"""


def test_every_help_imports_no_geometry_library():
    run = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    report = json.loads(run.stdout.strip().splitlines()[-1])
    assert {"", "joint", "joint hinge", "joint ball-socket", "joint slider", "analyze", "mold", "castable", "ribs",
            "pour-box", "demo"} <= set(report["helped"])
    assert report["statuses"] == [0]
    assert report["loaded"] == []
