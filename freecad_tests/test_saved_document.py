"""A document saved by an earlier workbench opens, recomputes and keeps its view providers.

``data/saved_by_workbench.FCStd`` was saved in the GUI by ``make_saved_document.py``
(a hinge, a castability analysis with its colours mesh, a two-piece mold, a rib
feature with its network). FreeCAD restores a proxy by the module and class its
file records: those must stay importable under those names whatever the
workbench's layout. The view providers are recorded in ``GuiDocument.xml``,
which headless FreeCAD does not read, so that part is checked in the file.
"""

from __future__ import annotations

import importlib
import json
import unittest
import xml.etree.ElementTree as ElementTree
import zipfile
from pathlib import Path

import FreeCAD

SAVED = Path(__file__).resolve().parent / "data" / "saved_by_workbench.FCStd"
PROXIES = {
    "FabHinge": ("Part::FeaturePython", "fabkernel_freecad.joint_features", "HingeFeature"),
    "FabCastabilityAnalysis": ("Part::FeaturePython", "fabkernel_freecad.castability_analysis", "CastabilityAnalysis"),
    "FabCastabilityAnalysis_colours": ("Mesh::FeaturePython", "fabkernel_freecad.castability_analysis", "CastabilityColours"),
    "FabShellRibs": ("Part::FeaturePython", "fabkernel_freecad.shell_ribs_feature", "ShellRibs"),
    "FabShellRibs_network": ("Mesh::FeaturePython", "fabkernel_freecad.shell_ribs_feature", "ShellRibsNetwork"),
}
"""Object name: (type, module, class) of the feature proxies the file records."""
VIEW_PROXIES = {
    "FabHinge": ("fabkernel_freecad.joint_gui", "ViewProviderJoint"),
    "FabCastabilityAnalysis": ("fabkernel_freecad.castability_gui", "ViewProviderCastabilityAnalysis"),
    "FabCastabilityAnalysis_colours": ("fabkernel_freecad.castability_gui", "ViewProviderCastabilityColours"),
    "FabShellRibs": ("fabkernel_freecad.shell_ribs_gui", "ViewProviderShellRibs"),
    "FabShellRibs_network": ("fabkernel_freecad.shell_ribs_gui", "ViewProviderShellRibsNetwork"),
}
"""Object name: (module, class) of the view provider proxies GuiDocument.xml records."""
COLOURED_MESHES = ("FabCastabilityAnalysis_colours", "FabShellRibs_network")
"""Meshes drawn with per-face colouring (their view's ``Coloring`` saved on)."""
MOLD_HALVES = {1: "MoldHalf1", 2: "MoldHalf2"}
PLAIN_OBJECTS = ("Sphere", "TwoPieceMold", "Shelf", *MOLD_HALVES.values())
VOLUME_TOLERANCE = 1e-6
"""Relative: a recomputed solid's volume against the one saved."""
COLOUR_TOLERANCE = 0.5 / 255 + 1e-6
"""A saved colour has 8 bits per channel."""


def saved_xml(member: str) -> ElementTree.Element:
    with zipfile.ZipFile(SAVED) as archive:
        return ElementTree.fromstring(archive.read(member))


def recorded_proxies(root: ElementTree.Element, element: str) -> dict[str, tuple[str, str]]:
    """Object name: (module, class) of the ``Proxy`` property of each ``element`` ("Object" or "ViewProvider")."""
    recorded = {}
    for node in root.iter(element):
        for prop in node.iter("Property"):
            python = prop.find("Python")
            if prop.get("name") == "Proxy" and python is not None:
                recorded[node.get("name")] = (python.get("module"), python.get("class"))
    return recorded


def view_property(root: ElementTree.Element, object_name: str, property_name: str) -> ElementTree.Element:
    """The value element of a view property saved in GuiDocument.xml."""
    for node in root.iter("ViewProvider"):
        if node.get("name") == object_name:
            for prop in node.iter("Property"):
                if prop.get("name") == property_name:
                    return prop[0]
    raise AssertionError(f"{object_name}: no {property_name} saved")


def unpacked_colour(value: str) -> tuple[float, float, float]:
    """(r, g, b) in 0..1 of FreeCAD's packed RGBA colour."""
    packed = int(value)
    return tuple(((packed >> shift) & 0xFF) / 255 for shift in (24, 16, 8))


def resolved(module: str, name: str) -> type:
    return getattr(importlib.import_module(module), name)


class SavedDocumentTest(unittest.TestCase):
    def setUp(self):
        self.doc = FreeCAD.openDocument(str(SAVED))
        self.saved_volumes = {obj.Name: obj.Shape.Volume for obj in self.doc.Objects if obj.isDerivedFrom("Part::Feature")}

    def tearDown(self):
        FreeCAD.closeDocument(self.doc.Name)

    def recompute_all(self):
        for obj in self.doc.Objects:
            obj.touch()
        self.doc.recompute()
        for obj in self.doc.Objects:
            self.assertEqual(obj.State, ["Up-to-date"], f"{obj.Label}: {obj.getStatusString()}")

    def test_the_file_records_the_workbench_proxies_and_they_resolve(self):
        recorded = recorded_proxies(saved_xml("Document.xml"), "Object")
        self.assertEqual(recorded, {name: (module, cls) for name, (_, module, cls) in PROXIES.items()})
        for name, (type_id, module, cls) in PROXIES.items():
            obj = self.doc.getObject(name)
            self.assertEqual(obj.TypeId, type_id, name)
            self.assertIs(type(obj.Proxy), resolved(module, cls), name)
        for name in PLAIN_OBJECTS:
            self.assertIsNotNone(self.doc.getObject(name), name)

    def test_the_view_providers_recorded_resolve_to_the_workbench_classes(self):
        root = saved_xml("GuiDocument.xml")
        self.assertEqual(recorded_proxies(root, "ViewProvider"), VIEW_PROXIES)
        for name, (module, cls) in VIEW_PROXIES.items():
            view_class = resolved(module, cls)
            self.assertTrue(callable(getattr(view_class, "getIcon", None)), f"{module}.{cls}")
        for name in COLOURED_MESHES:
            self.assertEqual(view_property(root, name, "Coloring").get("value"), "true", name)

    def test_the_mold_halves_keep_the_colours_of_their_sides(self):
        from fabkernel_freecad import mold_box_gui

        root = saved_xml("GuiDocument.xml")
        for half, name in MOLD_HALVES.items():
            shown = unpacked_colour(view_property(root, name, "ShapeColor").get("value"))
            for value, expected in zip(shown, mold_box_gui.half_colour(half)):
                self.assertAlmostEqual(value, expected, delta=COLOUR_TOLERANCE)

    def test_every_object_recomputes_to_its_saved_shape(self):
        self.recompute_all()
        hinge = self.doc.getObject("FabHinge")
        self.assertEqual(len(hinge.Shape.Solids), 2)
        self.assertTrue(hinge.Shape.isValid())
        self.assertTrue(all(solid.Volume > 0 for solid in hinge.Shape.Solids))
        ribs = self.doc.getObject("FabShellRibs")
        self.assertEqual(len(ribs.Shape.Solids), 1)
        self.assertTrue(ribs.Shape.isValid())
        self.assertAlmostEqual(ribs.Shape.Volume / ribs.SolidVolume.Value, 1.0, delta=VOLUME_TOLERANCE)
        for name in ("FabHinge", "FabShellRibs"):
            volume = self.doc.getObject(name).Shape.Volume
            self.assertAlmostEqual(volume / self.saved_volumes[name], 1.0, delta=VOLUME_TOLERANCE, msg=name)

    def test_the_analysis_and_the_networks_colour_every_facet(self):
        self.recompute_all()
        sphere = self.doc.getObject("Sphere")
        analysis = self.doc.getObject("FabCastabilityAnalysis")
        colours = self.doc.getObject("FabCastabilityAnalysis_colours")
        self.assertIs(analysis.Source, sphere)
        self.assertTrue(analysis.Castable)
        self.assertEqual(len(analysis.FaceClasses), sphere.Mesh.CountFacets)
        self.assertEqual(colours.Mesh.CountFacets, sphere.Mesh.CountFacets)
        self.assertEqual(len(colours.FaceColors), colours.Mesh.CountFacets)
        network = self.doc.getObject("FabShellRibs_network")
        self.assertIs(network.Ribs, self.doc.getObject("FabShellRibs"))
        self.assertGreater(network.Mesh.CountFacets, 0)
        self.assertEqual(len(network.FaceColors), network.Mesh.CountFacets)

    def test_the_mold_halves_are_closed_solids_with_their_reports(self):
        self.recompute_all()
        group = self.doc.getObject("TwoPieceMold")
        halves = {half: self.doc.getObject(name) for half, name in MOLD_HALVES.items()}
        self.assertEqual(sorted(obj.Name for obj in group.Group), sorted(MOLD_HALVES.values()))
        for half, obj in halves.items():
            self.assertEqual(obj.Half, half)
            self.assertTrue(obj.Mesh.isSolid())
            self.assertGreater(obj.Mesh.Volume, 0.0)
            self.assertTrue(obj.DemoldingClear)
            report = json.loads(obj.MoldReport)
            self.assertEqual(report["source"], "Sphere")
            self.assertAlmostEqual(obj.HalfVolume.Value, report["volumes_mm3"][f"half_{half}"], places=6)


if __name__ == "__main__":
    unittest.main()
