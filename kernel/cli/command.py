"""The ``fabkernel`` console script: the command line, interruptible from its first instant.

A Ctrl-C that lands inside the import of a geometry library (build123d,
OCP, numba) is not a clean KeyboardInterrupt: OCP's extension turns it into
"ImportError: initialization failed", and some import swallows it so the
command runs to the end regardless. So SIGINT is held (blocked) while the
command line is imported (:func:`main`) and while a handler imports what it
runs (:func:`held_interrupts`), and delivered right after, where the command
line catches it and exits with status 130 like an interrupted command. This
module imports nothing heavy itself.
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Iterator
from contextlib import contextmanager

EXIT_FAILURE = 1
"""Status of a command whose work failed (kernel, export, memory, a missing extra)."""

EXIT_USAGE = 2
"""Status of a command refused before any work (a parameter, input or output rule)."""

EXIT_INTERRUPTED = 130
"""The shell's status for a process ended by SIGINT (128 + 2)."""


@contextmanager
def held_interrupts() -> Iterator[None]:
    """A block during which SIGINT waits; a Ctrl-C pressed inside arrives as KeyboardInterrupt at its end.

    Handlers import the geometry libraries inside one (``with held_interrupts(): import ...``).
    """
    held = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, held)  # a Ctrl-C held during the block arrives here


def main() -> int:
    """Run the command line on ``sys.argv``; its exit status, or 130 when interrupted while starting."""
    try:
        with held_interrupts():
            from kernel.cli.app import main as run_command_line
        return run_command_line()
    except KeyboardInterrupt:
        print("fabkernel: interrupted", file=sys.stderr, flush=True)
        return EXIT_INTERRUPTED
