"""Make the kernel and its dependencies importable inside FreeCAD.

FreeCAD runs on the system Python; the kernel's dependencies (build123d and
its OCP, numpy, ...) live in an isolated virtual environment. This puts that
environment's site-packages *ahead of* Debian's dist-packages, whose older
numpy and fontTools would otherwise shadow the ones build123d needs.

The environment is, in order:
  1. ``$FABKERNEL_VENV`` (a virtual environment folder);
  2. the path written by ``scripts/install_freecad.sh`` in
     ``kernel_environment.txt`` beside this package;
  3. ``.venv`` of the checkout this workbench lives in.
With none of them (an Addon Manager install, which clones the whole
repository), only the checkout is added, and the packages are those of
FreeCAD's own Python: the Addon Manager installs only the allow-listed ones,
so commands whose packages are missing say so (:mod:`.capabilities`).
"""

from __future__ import annotations

import ctypes
import os
import site
import sys
from pathlib import Path

WORKBENCH_DIR = Path(__file__).resolve().parent.parent
CHECKOUT_DIR = WORKBENCH_DIR.parent
ENVIRONMENT_FILE = WORKBENCH_DIR / "kernel_environment.txt"
INSTALL_HINT = "run `bash scripts/install_freecad.sh` in the fabkernel checkout"


def _candidate_environments() -> list[Path]:
    candidates = []
    if os.environ.get("FABKERNEL_VENV"):
        candidates.append(Path(os.environ["FABKERNEL_VENV"]))
    if ENVIRONMENT_FILE.is_file():
        candidates.append(Path(ENVIRONMENT_FILE.read_text().strip()))
    candidates.append(CHECKOUT_DIR / ".venv")
    return candidates


def site_packages(environment: Path) -> Path | None:
    """``lib/pythonX.Y/site-packages`` of ``environment`` for this Python, if it exists."""
    version = f"python{sys.version_info.major}.{sys.version_info.minor}"
    folder = environment / "lib" / version / "site-packages"
    return folder if folder.is_dir() else None


def activate() -> Path | None:
    """Put the kernel environment first on ``sys.path``; return its site-packages.

    Idempotent. Uses ``site.addsitedir`` so the environment's ``.pth`` files
    (the editable install of the kernel among them) take effect, then moves
    every added entry to the front.
    """
    found = next((folder for folder in map(site_packages, _candidate_environments()) if folder), None)
    before = list(sys.path)
    if found is not None:
        preload_bundled_tbb(found)
        site.addsitedir(str(found))
    if (CHECKOUT_DIR / "kernel" / "__init__.py").is_file() and str(CHECKOUT_DIR) not in sys.path:
        sys.path.append(str(CHECKOUT_DIR))
    added = [entry for entry in sys.path if entry not in before]
    if found is not None and str(found) not in added and str(found) in sys.path:
        added.insert(0, str(found))  # already present (activated before): still put it first
    for entry in added:
        sys.path.remove(entry)
    sys.path[0:0] = added
    return found


def preload_bundled_tbb(found: Path) -> None:
    """Load adobe-lagrange's own TBB before FreeCAD's OCCT loads Debian's older one.

    Once Debian's libtbb12 is in the process (``import Part`` loads it),
    lagrange, which the rib cross-field needs, can't be imported: it needs
    newer TBB symbols. TBB keeps its old symbols, so OCCT runs on the newer
    library. Init.py calls :func:`activate` before anything imports Part.
    """
    bundled = found / "lagrange" / "libtbb.so.12"
    if bundled.is_file():
        ctypes.CDLL(str(bundled), mode=ctypes.RTLD_GLOBAL)


def check_kernel() -> None:
    """Import the kernel package (none of its dependencies), or raise ImportError saying how to install it.

    Packages the kernel's capabilities need are checked per command
    (:mod:`fabkernel_freecad.capabilities`): one that is missing disables
    only the commands that need it.
    """
    try:
        import kernel.core.optional  # noqa: F401
    except ImportError as err:
        raise ImportError(f"fabkernel: the kernel is not importable in FreeCAD ({err}); {INSTALL_HINT}") from err
