"""Paths of the workbench's ``Resources`` (icons, the preferences page).

App side and free of the kernel: InitGui, and every command whether or not
its packages are installed, finds its icon here without importing the
geometry code behind it.
"""

from __future__ import annotations

import os

RESOURCES_DIR = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "Resources")
"""The workbench's ``Resources`` folder, beside this package."""


def resource_path(*parts: str) -> str:
    """Absolute path of a file under the workbench's ``Resources`` folder."""
    return os.path.join(RESOURCES_DIR, *parts)


def icon_path(name: str) -> str:
    """Path of ``Resources/icons/<name>.svg``."""
    return resource_path("icons", f"{name}.svg")
