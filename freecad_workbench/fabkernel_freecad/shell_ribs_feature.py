"""The FabShellRibs feature and its FabShellRibsNetwork mesh: a shell reinforced with stress-optimal ribs.

App side only (never imports FreeCADGui). ``FabShellRibs`` (a
``Part::FeaturePython``) holds a :class:`~.shell_ribs_inputs.ShellRibsInputs` as
typed properties (:data:`PROPERTIES`); ``execute()`` runs
:func:`~.shell_ribs_pipeline.reinforce_shell` and assigns the reinforced solid
(the shell slab fused with the ribs) to ``Shape``, the figures to the read-only
"Result" group and the network to the hidden ``NetworkMesh`` /
``NetworkColours``. On a kernel error the message goes to the report view and
the feature keeps its last good shape. A document saved before a property
existed gets it, at its default, when it is opened.
``FabShellRibsNetwork`` (a ``Mesh::FeaturePython``) shows that network, one
colour per facet (``FaceColors``, drawn by FreeCAD's mesh view with ``Coloring``
on), copied from its linked ``Ribs`` on recompute. Saved documents record both
proxies by this module's path: they stay here.
"""

from __future__ import annotations

import FreeCAD

from kernel.reinforcement.settings import PLACEMENTS

from fabkernel_freecad.properties import HIDDEN, READ_ONLY, freecad_vector
from fabkernel_freecad.shell_ribs_inputs import LOAD_KINDS, ShellRibsInputs, ShellSourceError
from fabkernel_freecad.shell_ribs_mesh import has_faces, is_mesh_source
from fabkernel_freecad.shell_ribs_pipeline import ShellRibsResult, reinforce_shell
from fabkernel_freecad.stateless import StatelessProxy

OBJECT_NAME = "FabShellRibs"
NETWORK_SUFFIX = "_network"
SHELL_GROUP, SUPPORT_GROUP, LOAD_GROUP = "Shell", "Supports", "Load"
MATERIAL_GROUP, RIB_GROUP, RESULT_GROUP = "Material", "Ribs", "Result"
UNITS = {"App::PropertyPressure": "MPa", "App::PropertyForce": "N"}
"""Properties read and written in these units (FreeCAD's internal ones are kPa and mN)."""

PROPERTIES = (
    ("App::PropertyLength", "MeshSize", SHELL_GROUP, "mesh_size",
     "Largest triangle edge when a Part shape is meshed for the kernel (mm; 0: a fifth of the cell size)"),
    ("App::PropertyBool", "SupportBoundary", SUPPORT_GROUP, "support_boundary", "Fix every boundary vertex of the shell"),
    ("App::PropertyVectorList", "SupportLoopPoints", SUPPORT_GROUP, "support_loop_points",
     "Fix the boundary loop nearest to each point (mm): the selector for a mesh"),
    ("App::PropertyVectorList", "SupportPlanePoints", SUPPORT_GROUP, "support_plane_points",
     "A point (mm) of each support plane; the vertices near the plane are fixed"),
    ("App::PropertyVectorList", "SupportPlaneNormals", SUPPORT_GROUP, "support_plane_normals",
     "The normal of each support plane, one per point"),
    ("App::PropertyLength", "SupportPlaneTolerance", SUPPORT_GROUP, "support_plane_tolerance",
     "Vertices this close to a support plane are fixed (mm)"),
    ("App::PropertyEnumeration", "LoadKind", LOAD_GROUP, "load_kind",
     "Total force along the direction, force per area along it, pressure along the normals, or none (gravity alone)"),
    ("App::PropertyForce", "TotalForce", LOAD_GROUP, "total_force", "The load, spread uniformly over the loaded faces (N)"),
    ("App::PropertyPressure", "ForcePerArea", LOAD_GROUP, "force_per_area",
     "Load per area (N/mm^2 = MPa): along the direction, or along the normals for a pressure"),
    ("App::PropertyVector", "LoadDirection", LOAD_GROUP, "load_direction", "Direction of the load (used as a unit vector)"),
    ("App::PropertyFloat", "GravityDensity", LOAD_GROUP, "gravity_density",
     "Density of a layer whose weight loads the whole shell (kg/m^3; 0: no weight)"),
    ("App::PropertyLength", "GravityThickness", LOAD_GROUP, "gravity_thickness",
     "Thickness of the weighing layer (mm; 0: the shell thickness)"),
    ("App::PropertyVector", "GravityDirection", LOAD_GROUP, "gravity_direction", "Direction of gravity"),
    ("App::PropertyPressure", "YoungsModulus", MATERIAL_GROUP, "youngs_modulus", "Young's modulus E (MPa)"),
    ("App::PropertyPressure", "AllowedStress", MATERIAL_GROUP, "allowed_stress",
     "sigma_0, the bound on every block's largest stress (MPa)"),
    ("App::PropertyLength", "ShellThickness", RIB_GROUP, "shell_thickness", "h_s, the constant thickness of the shell kept (mm)"),
    ("App::PropertyLength", "MaxThickness", RIB_GROUP, "max_thickness", "h_max, the tallest rib, out of the surface (mm)"),
    ("App::PropertyLength", "MinThickness", RIB_GROUP, "min_thickness", "The lowest rib (mm), below the largest"),
    ("App::PropertyLength", "CellSize", RIB_GROUP, "cell_size", "H, the target spacing of the ribs (mm)"),
    ("App::PropertyLength", "MinFeature", RIB_GROUP, "min_feature", "Nothing thinner than this in the solid (mm): the printer's smallest wall"),
    ("App::PropertyEnumeration", "RibPlacement", RIB_GROUP, "rib_placement",
     "Ribs standing on the shell, centered across it (half beyond each face), or auto: centered where they work "
     "mostly in tension"),
    ("App::PropertyInteger", "Iterations", RIB_GROUP, "iterations", "Largest number of local-global iterations of the cell optimization"),
)
"""(type, name, group, :class:`ShellRibsInputs` field, tooltip) of the plain input properties;
``Source``, ``SupportElements`` and ``LoadElements`` are links (see :func:`add_input_properties`)."""
ENUMERATIONS = {"LoadKind": LOAD_KINDS, "RibPlacement": PLACEMENTS}
"""The values of the enumeration properties."""

RESULT_PROPERTIES = (
    ("App::PropertyVolume", "RibVolume", "The ribs' volume, the optimizer's sum of (3.1) (mm^3)"),
    ("App::PropertyVolume", "SolidVolume", "Volume of the reinforced solid: shell slab and ribs (mm^3)"),
    ("App::PropertyVolume", "ShellVolume", "Volume of the shell slab alone, h_s times the area (mm^3)"),
    ("App::PropertyFloat", "LargestStressRatio", "The largest block stress over sigma_0 (at most 1 when the design holds)"),
    ("App::PropertyInteger", "OverloadedBlocks", "Blocks over sigma_0 that are full at h_max (0: the design holds)"),
    ("App::PropertyInteger", "Cells", "Cells of the network"),
    ("App::PropertyInteger", "NetworkTriangles", "Triangles of the cell network"),
    ("App::PropertyInteger", "ShellTriangles", "Triangles of the shell mesh the kernel was given"),
    ("App::PropertyInteger", "SupportedVertices", "Fixed vertices of the shell mesh"),
    ("App::PropertyVector", "LoadSum", "Sum of the forces on the shell's vertices (N)"),
    ("App::PropertyFloat", "Seconds", "Wall time of the run, s"),
)
NETWORK_PROPERTIES = (
    ("Mesh::PropertyMeshKernel", "NetworkMesh", "The cell network's blocks as strips (what FabShellRibsNetwork shows)"),
    ("App::PropertyColorList", "NetworkColours", "One colour per facet of NetworkMesh: the block's thickness, log scale"),
)


def is_shell_ribs(obj) -> bool:
    """True for a FabShellRibs feature."""
    return isinstance(getattr(obj, "Proxy", None), ShellRibs)


def is_network_mesh(obj) -> bool:
    """True for a FabShellRibsNetwork mesh."""
    return isinstance(getattr(obj, "Proxy", None), ShellRibsNetwork)


def can_reinforce(obj) -> bool:
    """True for a mesh or a Part object with faces that is not itself a reinforcement or its network."""
    if is_shell_ribs(obj) or is_network_mesh(obj):
        return False
    return is_mesh_source(obj) or has_faces(obj)


def _read(obj, property_type: str, name: str):
    value = getattr(obj, name)
    if property_type in UNITS:
        return float(value.getValueAs(UNITS[property_type]))
    if property_type == "App::PropertyLength":
        return float(value.Value)
    if property_type == "App::PropertyVector":
        return (value.x, value.y, value.z)
    if property_type == "App::PropertyVectorList":
        return tuple((vector.x, vector.y, vector.z) for vector in value)
    return value


def _write(obj, property_type: str, name: str, value) -> None:
    if property_type in UNITS:
        value = FreeCAD.Units.Quantity(f"{float(value)!r} {UNITS[property_type]}")
    elif property_type == "App::PropertyVector":
        value = freecad_vector(value)
    elif property_type == "App::PropertyVectorList":
        value = [freecad_vector(vector) for vector in value]
    elif property_type == "App::PropertyInteger":
        value = int(value)
    setattr(obj, name, value)


def add_input_properties(obj) -> None:
    """Add the links (``Source``, ``SupportElements``, ``LoadElements``) and :data:`PROPERTIES` to ``obj``."""
    obj.addProperty("App::PropertyLinkSub", "Source", SHELL_GROUP,
                    "The mesh, shell or faces to reinforce (faces of a Part shape; none listed: all its faces)")
    obj.addProperty("App::PropertyLinkSubList", "SupportElements", SUPPORT_GROUP,
                    "Edges, faces or vertices of Part objects: the shell's vertices on them are fixed")
    obj.addProperty("App::PropertyLinkSub", "LoadElements", LOAD_GROUP,
                    "Faces of the source that carry the load (none: the whole shell)")
    for property_type, name, group, _, tooltip in PROPERTIES:
        obj.addProperty(property_type, name, group, tooltip)
    for name, values in ENUMERATIONS.items():
        setattr(obj, name, list(values))


def add_missing_input_properties(obj) -> None:
    """Add the :data:`PROPERTIES` that a document saved by an older version lacks, with their defaults."""
    defaults = ShellRibsInputs()
    for property_type, name, group, field_name, tooltip in PROPERTIES:
        if name not in obj.PropertiesList:
            obj.addProperty(property_type, name, group, tooltip)
            if name in ENUMERATIONS:
                setattr(obj, name, list(ENUMERATIONS[name]))
            _write(obj, property_type, name, getattr(defaults, field_name))


def add_result_properties(obj) -> None:
    for property_type, name, tooltip in RESULT_PROPERTIES:
        obj.addProperty(property_type, name, RESULT_GROUP, tooltip)
        obj.setEditorMode(name, READ_ONLY)
    for property_type, name, tooltip in NETWORK_PROPERTIES:
        obj.addProperty(property_type, name, RESULT_GROUP, tooltip)
        obj.setEditorMode(name, HIDDEN)


def write_inputs(obj, inputs: ShellRibsInputs) -> None:
    """Set every input property of ``obj`` from ``inputs``."""
    obj.Source = (inputs.source, list(inputs.shell_faces)) if inputs.source is not None else None
    obj.SupportElements = [(element_obj, tuple(names)) for element_obj, names in inputs.support_elements]
    obj.LoadElements = (inputs.source, list(inputs.load_faces)) if inputs.load_faces and inputs.source is not None else None
    for property_type, name, _, field_name, _ in PROPERTIES:
        _write(obj, property_type, name, getattr(inputs, field_name))


def inputs_of(obj) -> ShellRibsInputs:
    """The :class:`ShellRibsInputs` a FabShellRibs feature's properties hold.

    Raises
    ------
    ShellSourceError
        ``LoadElements`` names another object than the source.
    """
    source, shell_faces = obj.Source if obj.Source is not None else (None, ())
    load_faces = ()
    if obj.LoadElements is not None:
        load_object, load_faces = obj.LoadElements
        if load_object is not source:
            raise ShellSourceError(f"{obj.Label}: LoadElements must be faces of the source {getattr(source, 'Label', None)}")
    values = {field_name: _read(obj, property_type, name) for property_type, name, _, field_name, _ in PROPERTIES}
    elements = tuple((element_obj, tuple(names)) for element_obj, names in obj.SupportElements)
    return ShellRibsInputs(source=source, shell_faces=tuple(shell_faces), support_elements=elements,
                           load_faces=tuple(load_faces), **values)


def write_result(obj, result: ShellRibsResult) -> None:
    """Fill the "Result" group and the hidden network of ``obj`` from ``result`` and set its shape."""
    figures = result.figures()
    obj.RibVolume = figures["rib_volume"]
    obj.SolidVolume = figures["solid_volume"]
    obj.ShellVolume = figures["shell_volume"]
    obj.LargestStressRatio = figures["largest_stress_ratio"]
    obj.OverloadedBlocks = figures["overloaded_blocks"]
    obj.Cells = figures["cells"]
    obj.NetworkTriangles = figures["network_triangles"]
    obj.ShellTriangles = figures["shell_triangles"]
    obj.SupportedVertices = figures["supported_vertices"]
    obj.LoadSum = FreeCAD.Vector(*figures["load_sum"])
    obj.Seconds = figures["seconds"]
    obj.NetworkMesh = result.network_mesh()
    obj.NetworkColours = result.network_colours()
    obj.Shape = result.solid.shape


class ShellRibs(StatelessProxy):
    """Proxy of FabShellRibs: the reinforced solid of its inputs, recomputed by the kernel."""

    def __init__(self, obj):
        obj.Proxy = self
        add_input_properties(obj)
        add_result_properties(obj)
        obj.setEditorMode("Placement", HIDDEN)  # the solid lies where the shell is
        write_inputs(obj, ShellRibsInputs())

    def onDocumentRestored(self, obj):
        add_missing_input_properties(obj)

    def execute(self, obj):
        try:
            result = reinforce_shell(inputs_of(obj))
        except Exception as err:
            FreeCAD.Console.PrintError(f"{obj.Label}: {err}\n")
            raise
        write_result(obj, result)


class ShellRibsNetwork(StatelessProxy):
    """Proxy of FabShellRibsNetwork: the linked reinforcement's network, one colour per facet."""

    def __init__(self, obj):
        obj.Proxy = self
        obj.addProperty("App::PropertyLink", "Ribs", "Network", "The reinforcement whose cell network is shown")
        obj.addProperty("App::PropertyColorList", "FaceColors", "Network", "One colour per facet: the block's thickness, log scale")
        obj.setEditorMode("FaceColors", READ_ONLY)
        obj.setEditorMode("Placement", HIDDEN)

    def execute(self, obj):
        try:
            ribs = obj.Ribs
            if ribs is None or not is_shell_ribs(ribs):
                raise ValueError("no Ribs linked: link a FabShellRibs feature")
            if len(ribs.NetworkColours) != ribs.NetworkMesh.CountFacets:
                raise ValueError(f"{ribs.Label}: its network is stale; recompute it")
        except Exception as err:
            FreeCAD.Console.PrintError(f"{obj.Label}: {err}\n")
            raise
        obj.Mesh = ribs.NetworkMesh.copy()
        obj.FaceColors = list(ribs.NetworkColours)


def _attach_view_providers(ribs, network) -> None:
    if FreeCAD.GuiUp:
        from fabkernel_freecad import shell_ribs_gui

        shell_ribs_gui.attach_ribs_view_provider(ribs.ViewObject)
        if network is not None:
            shell_ribs_gui.attach_network_view_provider(network.ViewObject)


def make_network_mesh(doc, ribs, name: str | None = None):
    """Add a FabShellRibsNetwork of ``ribs`` (label ``<label>_network``) to ``doc``; not recomputed."""
    network = doc.addObject("Mesh::FeaturePython", name or f"{ribs.Name}{NETWORK_SUFFIX}")
    ShellRibsNetwork(network)
    network.Ribs = ribs
    network.Label = f"{ribs.Label}{NETWORK_SUFFIX}"
    return network


def network_meshes(ribs) -> list:
    """The FabShellRibsNetwork meshes showing ``ribs``."""
    return [obj for obj in ribs.InList if is_network_mesh(obj) and obj.Ribs == ribs]


def make_shell_ribs(doc, source=None, name: str = OBJECT_NAME, inputs: ShellRibsInputs | None = None,
                    with_network: bool = True, **values):
    """Add a FabShellRibs feature to ``doc`` (and its FabShellRibsNetwork mesh); returns the feature.

    Parameters
    ----------
    doc : FreeCAD.Document
    source : Mesh::Feature or an object with a Part shape, optional
        Overrides ``inputs.source``; the shell is all its faces unless ``inputs`` lists some.
    name : str
        Object name (the network's is ``<name>_network``).
    inputs : ShellRibsInputs, optional
        The defaults when None.
    with_network : bool
        Also add the network mesh.
    **values
        Property values by property name (``ShellThickness=0.5``, ``SupportElements=[(plane, "Edge1")]``).

    The view providers are attached only when the GUI is up. The document is not recomputed.
    """
    inputs = inputs or ShellRibsInputs()
    if source is not None:
        inputs = inputs.with_(source=source)
    ribs = doc.addObject("Part::FeaturePython", name)
    ShellRibs(ribs)
    if inputs.source is not None:
        ribs.Label = f"{inputs.source.Label} ribs"
    write_inputs(ribs, inputs)
    for property_name, value in values.items():
        setattr(ribs, property_name, value)
    network = make_network_mesh(doc, ribs) if with_network else None
    _attach_view_providers(ribs, network)
    return ribs


def add_shell_ribs(doc, result: ShellRibsResult, name: str = OBJECT_NAME):
    """Add a computed ``result`` to ``doc``: the FabShellRibs feature holding its inputs and
    solid, and its FabShellRibsNetwork mesh; both up to date (no kernel run). Returns
    ``(ribs, network)``. If adding fails, what was added is removed and the error raised.
    No transaction is opened (the GUI command runs this inside one).
    """
    created = []
    try:
        ribs = doc.addObject("Part::FeaturePython", name)
        created.append(ribs)
        ShellRibs(ribs)
        ribs.Label = f"{result.inputs.source_label} ribs"
        write_inputs(ribs, result.inputs)
        write_result(ribs, result)
        network = make_network_mesh(doc, ribs)
        created.append(network)
        network.Mesh = result.network_mesh()
        network.FaceColors = result.network_colours()
        for obj in created:
            obj.purgeTouched()
    except Exception:
        for obj in reversed(created):
            if doc.getObject(obj.Name) is not None:
                doc.removeObject(obj.Name)
        raise
    _attach_view_providers(ribs, network)
    return ribs, network
