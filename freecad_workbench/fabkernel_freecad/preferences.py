"""Workbench preferences (App side): the default clearance per printer kind.

Stored in FreeCAD's parameter tree under ``Mod/FabKernel``; the preferences
page (``Resources/ui/preferences.ui``) edits the same entries. Defaults follow
the thesis (003_f7a2dd4ed5d9d5f1 §2.10.1: the clearance depends on the
printer, 0.2-0.4 mm): FDM 0.3 mm, SLA 0.2 mm.
"""

from __future__ import annotations

import FreeCAD

PARAMETER_PATH = "User parameter:BaseApp/Preferences/Mod/FabKernel"
PRINTER_KINDS = ("FDM", "SLA")
DEFAULT_CLEARANCES = {"FDM": 0.3, "SLA": 0.2}
"""Factory default clearance c per printer kind, mm."""


def _parameters():
    return FreeCAD.ParamGet(PARAMETER_PATH)


def printer_kind() -> str:
    """The selected printer kind, "FDM" or "SLA" (stored as the combo box index)."""
    index = _parameters().GetInt("PrinterKind", 0)
    return PRINTER_KINDS[index] if 0 <= index < len(PRINTER_KINDS) else PRINTER_KINDS[0]


def clearance_for(kind: str) -> float:
    """Default clearance (mm) for printer ``kind``, as the user set it."""
    if kind not in DEFAULT_CLEARANCES:
        raise ValueError(f"printer kind = {kind!r}: must be one of {', '.join(PRINTER_KINDS)}")
    return _parameters().GetFloat(f"Clearance{kind}", DEFAULT_CLEARANCES[kind])


def default_clearance() -> float:
    """Clearance (mm) new joints start with: the one of the selected printer kind."""
    return clearance_for(printer_kind())


def set_printer(kind: str, clearance: float | None = None) -> None:
    """Select printer ``kind`` and optionally set its clearance (mm)."""
    if kind not in DEFAULT_CLEARANCES:
        raise ValueError(f"printer kind = {kind!r}: must be one of {', '.join(PRINTER_KINDS)}")
    _parameters().SetInt("PrinterKind", PRINTER_KINDS.index(kind))
    if clearance is not None:
        if not clearance > 0:
            raise ValueError(f"clearance = {clearance!r}: must be > 0")
        _parameters().SetFloat(f"Clearance{kind}", float(clearance))
