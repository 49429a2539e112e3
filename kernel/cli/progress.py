"""What the command line prints, fitted to where it goes.

The kernel reports long jobs through ``progress(done, total, message)``;
:class:`Reporter` turns that into a bar redrawn with ``\\r`` only when stderr
is a terminal, and otherwise into one plain line per stage
(``fabkernel: <message>``), printed when the stage changes, so logs and
pipes never see a ``\\r``. A stage is the message with its numbers left
out ("E = 0.31" and "E = 0.12" are one stage). ``--quiet`` prints nothing
but errors; ``--json`` makes the command's JSON report the only stdout.
"""

from __future__ import annotations

import json
import re
import sys
from typing import TextIO

STAGE_PREFIX = "fabkernel: "
"""Start of every stage line on a stream that is not a terminal (errors start ``fabkernel: error:``/``failed:``)."""

BAR_WIDTH = 20
"""Characters of the terminal progress bar."""

_NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")


def stage_of(message: str) -> str:
    """The stage a progress message belongs to: the message with its numbers replaced by ``#``."""
    return _NUMBER.sub("#", message)


class Reporter:
    """Progress, human lines and the JSON report of one command.

    Parameters
    ----------
    quiet : bool
        Print nothing but errors (no progress, no summary lines).
    json_output : bool
        Print the report passed to :meth:`result` as JSON to stdout, and no summary lines.
    out, err : text streams, default sys.stdout, sys.stderr
    terminal : bool or None
        Draw a bar; default: whether ``err`` is a terminal.
    """

    def __init__(self, quiet: bool = False, json_output: bool = False, out: TextIO | None = None,
                 err: TextIO | None = None, terminal: bool | None = None):
        self.quiet, self.json_output = quiet, json_output
        self.out = sys.stdout if out is None else out
        self.err = sys.stderr if err is None else err
        self.terminal = _is_terminal(self.err) if terminal is None else terminal
        self._stage: str | None = None
        self._bar_open = False

    def progress(self, done: int, total: int, message: str) -> None:
        """The kernel's progress callback: a bar frame on a terminal, else a line when the stage changes."""
        if self.quiet:
            return
        if self.terminal:
            self._frame(done, total, message)
            return
        stage = stage_of(message)
        if stage != self._stage:
            self._stage = stage
            print(f"{STAGE_PREFIX}{message}", file=self.err, flush=True)

    def _frame(self, done: int, total: int, message: str) -> None:
        filled = BAR_WIDTH * min(max(done, 0), max(total, 1)) // max(total, 1)
        print(f"\r[{'#' * filled}{'.' * (BAR_WIDTH - filled)}] {done}/{total} {message:<24}", end="",
              file=self.err, flush=True)
        self._bar_open = done < total
        if not self._bar_open:
            print(file=self.err, flush=True)

    def say(self, text: str) -> None:
        """A line for people on stdout (summary, paths written); none under ``--quiet`` or ``--json``."""
        if not (self.quiet or self.json_output):
            self.end_bar()
            print(text, file=self.out, flush=True)

    def result(self, report: dict) -> None:
        """The command's JSON report, printed to stdout under ``--json``."""
        if self.json_output:
            print(json.dumps(report, indent=2), file=self.out, flush=True)

    def error(self, kind: str, text: str) -> None:
        """``fabkernel: <kind>: <text>`` on stderr, whatever the mode (kind: error, failed, interrupted)."""
        self.end_bar()
        print(f"{STAGE_PREFIX}{kind}: {text}" if text else f"{STAGE_PREFIX}{kind}", file=self.err, flush=True)

    def end_bar(self) -> None:
        """End an unfinished bar's line, so what follows starts on its own line."""
        if self._bar_open:
            print(file=self.err, flush=True)
            self._bar_open = False


def _is_terminal(stream: TextIO) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False
