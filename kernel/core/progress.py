"""Progress reports of long work: one callback type, and a stage helper.

Every long kernel function takes ``progress(done, total, message)`` and calls
it as it goes; the command line prints it (:mod:`kernel.cli.progress`), the
workbench moves its bar. :func:`stage` maps a callback onto a share of a
larger job, so a pipeline of stages reports one bar from 0 to ``total``.
"""

from __future__ import annotations

from collections.abc import Callable

Progress = Callable[[int, int, str], None]
"""``progress(done, total, message)``: ``done`` of ``total`` steps, and what is running."""


def stage(progress: Progress | None, start: float, end: float, total: int = 100) -> Progress:
    """``progress`` seen as a stage spanning the shares ``[start, end]`` (0..1) of ``total`` steps.

    The stage's own ``(done, total)`` is clamped to 0..1 and mapped linearly
    into ``[start, end]``; messages pass unchanged; ``None`` gives a callback
    that does nothing.
    """

    def report(done: int, stage_total: int, message: str) -> None:
        if progress is not None:
            share = min(max(done / stage_total if stage_total else 1.0, 0.0), 1.0)
            progress(int(round(total * (start + (end - start) * share))), total, message)

    return report
