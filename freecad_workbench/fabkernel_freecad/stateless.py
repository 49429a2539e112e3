"""A base for proxies that keep no state of their own in the saved document.

FreeCAD pickles a proxy's state with ``dumps``/``loads`` (1.x) or
``__getstate__``/``__setstate__`` (0.20); everything fabkernel's proxies need
lives in the object's properties, so they save nothing.
"""

from __future__ import annotations


class StatelessProxy:
    """Proxy mixin: nothing to save, nothing to restore."""

    def dumps(self):
        return None

    def loads(self, state):
        return None

    __getstate__ = dumps
    __setstate__ = loads
