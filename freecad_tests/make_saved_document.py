"""Regenerate ``freecad_tests/data/saved_by_workbench.FCStd``, the document test_saved_document opens.

Run in the FreeCAD GUI, so that the view providers are saved too (GuiDocument.xml)::

    bash freecad_tests/make_saved_document.sh

It builds, with the workbench as it is, a hinge, a castability analysis of a
small sphere mesh (with its colours mesh), a two-piece mold of that sphere on
a given plane (no plane search) and a rib feature on a small Part plane, all
with coarse settings so that the file stays small (< 1 MB), recomputes and
saves. The file is committed: it stands for the documents users saved with
an older workbench, so regenerate it only on purpose (a new saved object).
"""

from __future__ import annotations

import os
import sys
import traceback
from pathlib import Path

import FreeCAD
import Mesh

OUTPUT = Path(os.environ.get("FABKERNEL_SAVED_DOCUMENT", Path(__file__).resolve().parent / "data" / "saved_by_workbench.FCStd"))
STATUS = Path(os.environ.get("FABKERNEL_SAVED_STATUS", "/tmp/fabkernel_make_saved_document.status"))
"""Gets "passed" or "failed": FreeCAD's exit status does not carry the result."""
SPHERE = (8.0, 12)
"""Radius (mm) and sampling of the sphere mesh analysed and moulded."""
MOLD_PLANE = (0.0, 0.0, 1.0, 0.0)
"""The sphere's equator, n.x = o: castable, so the mold needs no plane search."""
RIBS_PLANE = (40.0, 20.0)
"""Length and width (mm) of the Part::Plane reinforced, on its short edges."""
RIBS_VALUES = {"ShellThickness": 0.5, "MeshSize": 4.0, "CellSize": 10.0, "Iterations": 5}
"""Coarse rib settings: a few hundred triangles, a few cells."""


def build(doc) -> None:
    """Add the saved objects to ``doc`` and recompute it."""
    from fabkernel_freecad.castability_analysis import make_castability_analysis, make_colour_mesh
    from fabkernel_freecad.joint_features import make_joint
    from fabkernel_freecad.mold_box_feature import make_two_piece_mold
    from fabkernel_freecad.shell_ribs_feature import make_shell_ribs

    make_joint(doc, "hinge", Radius=4, Length=16)
    sphere = doc.addObject("Mesh::Feature", "Sphere")
    sphere.Mesh = Mesh.createSphere(*SPHERE)
    sphere.Placement.Base = FreeCAD.Vector(40, 0, 0)
    analysis = make_castability_analysis(doc, sphere)
    make_colour_mesh(doc, analysis)
    doc.recompute()
    make_two_piece_mold(doc, sphere, plane=MOLD_PLANE)
    shelf = doc.addObject("Part::Plane", "Shelf")
    shelf.Length, shelf.Width = RIBS_PLANE
    shelf.Placement.Base = FreeCAD.Vector(0, 40, 0)
    doc.recompute()
    make_shell_ribs(doc, shelf, SupportElements=[(shelf, ("Edge1", "Edge3"))], **RIBS_VALUES)
    doc.recompute()
    invalid = [f"{obj.Label}: {obj.State}" for obj in doc.Objects if "Invalid" in obj.State or "Touched" in obj.State]
    if invalid:
        raise RuntimeError(f"not up to date: {invalid}")


def main() -> None:
    """Build and save the document; quit FreeCAD (the GUI through its event loop)."""
    status = 1
    try:
        if not FreeCAD.GuiUp:
            raise RuntimeError("run this in the FreeCAD GUI (make_saved_document.sh): view providers are saved only there")
        doc = FreeCAD.newDocument("SavedByWorkbench")
        build(doc)
        OUTPUT.parent.mkdir(parents=True, exist_ok=True)
        doc.saveAs(str(OUTPUT))
        print(f"make_saved_document: {len(doc.Objects)} objects, {OUTPUT.stat().st_size} bytes in {OUTPUT}", flush=True)
        status = 0
    except Exception:
        traceback.print_exc()
        sys.stdout.flush()
    finally:
        STATUS.write_text("passed\n" if status == 0 else "failed\n")
        if FreeCAD.GuiUp:
            from PySide import QtCore, QtGui

            QtCore.QTimer.singleShot(0, QtGui.QApplication.instance().quit)


if FreeCAD.GuiUp:
    from PySide import QtCore

    QtCore.QTimer.singleShot(0, main)
else:
    main()
