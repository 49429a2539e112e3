"""The ``fabkernel`` console script: the command line, interruptible from its first instant.

Importing :mod:`kernel.cli.app` takes seconds (build123d, OCP, numba), and a
Ctrl-C that lands inside those imports is not a clean KeyboardInterrupt:
OCP's extension turns it into "ImportError: initialization failed", and
some import swallows it so the command runs to the end regardless. So
SIGINT is held (blocked) while the command line is imported and delivered
right after, where :func:`main` catches it and exits with status 130 like
an interrupted command. This module imports nothing heavy itself.
"""

from __future__ import annotations

import signal
import sys

EXIT_INTERRUPTED = 130
"""The shell's status for a process ended by SIGINT (128 + 2)."""


def main() -> int:
    """Run the command line on ``sys.argv``; its exit status, or 130 when interrupted while starting."""
    try:
        held = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            from kernel.cli.app import main as run_command_line
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, held)  # a Ctrl-C held during the imports arrives here
        return run_command_line()
    except KeyboardInterrupt:
        print("fabkernel: interrupted", file=sys.stderr, flush=True)
        return EXIT_INTERRUPTED
