"""Parametric joints as FeaturePython objects: FabHinge, FabBallSocket, FabSlider.

App side only (never imports FreeCADGui). Each feature's properties are the
kernel joint's parameters (``App::PropertyLength`` for lengths,
``App::PropertyAngle`` for angles, so units and expressions work); the
derived values of the thesis tables appear read-only in the "Derived" group.
``execute()`` builds the joint with :mod:`kernel.joints` and sets ``Shape``
to the compound of body A and body B; ``Placement`` positions the joint.

If the kernel rejects a value, ``execute()`` reports the kernel's message and
raises, so FreeCAD marks the feature as failed and it keeps its last shape.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import build123d as bd
import FreeCAD

from kernel.core.parameters import UNIT_ANGLE, UNIT_LENGTH
from kernel.joints import BallSocket, Hinge, JointResult, Slider

from fabkernel_freecad import preferences
from fabkernel_freecad.properties import READ_ONLY, number
from fabkernel_freecad.shape_bridge import to_part_shape
from fabkernel_freecad.stateless import StatelessProxy

PROPERTY_TYPES = {UNIT_LENGTH: "App::PropertyLength", UNIT_ANGLE: "App::PropertyAngle"}
DERIVED_GROUP = "Derived"


@dataclass(frozen=True)
class JointSpec:
    """How one kernel joint maps onto FreeCAD properties.

    Attributes
    ----------
    joint_name : str
        Kernel joint name, e.g. ``"hinge"``.
    kernel_type : type
        The kernel dataclass.
    group : str
        Property group of the inputs.
    inputs : tuple of (property name, field name)
        Editable properties and the kernel fields they feed. A length field
        whose kernel default is None reads 0 as "unset" (derived by the table).
    limit_switch : (property name, field names) or None
        A bool property that, when off, passes None for those angle fields.
    unset_angles : dict of field name to float
        Shown values (deg) of switchable angle fields while the switch is off.
    derived : tuple of (property name, attribute, property type)
        Read-only properties filled from the kernel joint after a build.
    motion_unit : str
        ``"mm"`` or ``"deg"``: the type of RangeStart / RangeEnd.
    """

    joint_name: str
    kernel_type: type
    group: str
    inputs: tuple[tuple[str, str], ...]
    derived: tuple[tuple[str, str, str], ...]
    motion_unit: str
    limit_switch: tuple[str, tuple[str, ...]] | None = None
    unset_angles: dict[str, float] = dataclasses.field(default_factory=dict)


LENGTH, ANGLE, INTEGER = "App::PropertyLength", "App::PropertyAngle", "App::PropertyInteger"

HINGE_SPEC = JointSpec(
    joint_name="hinge",
    kernel_type=Hinge,
    group="Hinge",
    inputs=(
        ("Radius", "radius"),
        ("Length", "length"),
        ("Clearance", "clearance"),
        ("MinAngle", "min_angle"),
        ("MaxAngle", "max_angle"),
        ("NotchLength", "notch_length"),
        ("LeafWidth", "leaf_width"),
        ("LeafThickness", "leaf_thickness"),
    ),
    derived=(
        ("KnuckleCount", "knuckle_count", INTEGER),
        ("KnuckleLength", "knuckle_length", LENGTH),
        ("PinRadius", "pin_radius", LENGTH),
        ("PinLength", "pin_length", LENGTH),
        ("BoreRadius", "bore_radius", LENGTH),
        ("RotationLimitLength", "rotation_limit_length", LENGTH),
        ("LeafLimitAngle", "leaf_limit_angle", ANGLE),
    ),
    motion_unit=UNIT_ANGLE,
    limit_switch=("LimitRotation", ("min_angle", "max_angle")),
    unset_angles={"min_angle": -90.0, "max_angle": 90.0},
)

BALL_SOCKET_SPEC = JointSpec(
    joint_name="ball_socket",
    kernel_type=BallSocket,
    group="BallSocket",
    inputs=(
        ("Radius", "radius"),
        ("PinLength", "pin_length"),
        ("Clearance", "clearance"),
        ("SocketThickness", "socket_thickness"),
        ("MinAngle", "min_angle"),
        ("MaxAngle", "max_angle"),
        ("BaseHeight", "base_height"),
    ),
    derived=(
        ("WallThickness", "wall_thickness", LENGTH),
        ("SocketInnerRadius", "socket_inner_radius", LENGTH),
        ("BallRadius", "ball_radius", LENGTH),
        ("PinRadius", "pin_radius", LENGTH),
        ("OpeningHalfAngle", "opening_half_angle", ANGLE),
    ),
    motion_unit=UNIT_ANGLE,
)

SLIDER_SPEC = JointSpec(
    joint_name="slider",
    kernel_type=Slider,
    group="Slider",
    inputs=(
        ("Width", "width"),
        ("Height", "height"),
        ("Length", "length"),
        ("SliderLength", "slider_length"),
        ("Clearance", "clearance"),
        ("RailThickness", "rail_thickness"),
        ("InitialTranslation", "initial_translation"),
        ("PlateThickness", "plate_thickness"),
    ),
    derived=(
        ("WallThickness", "wall_thickness", LENGTH),
        ("PinWidth", "pin_width", LENGTH),
        ("SliderWidth", "slider_width", LENGTH),
        ("SliderHeight", "slider_height", LENGTH),
    ),
    motion_unit=UNIT_LENGTH,
)

SPECS = {spec.joint_name: spec for spec in (HINGE_SPEC, BALL_SOCKET_SPEC, SLIDER_SPEC)}


def _field(spec: JointSpec, field_name: str) -> dataclasses.Field:
    return next(field for field in dataclasses.fields(spec.kernel_type) if field.name == field_name)


def _tooltip(field: dataclasses.Field) -> str:
    meta = field.metadata
    symbol = f"{meta['symbol']}, " if meta["symbol"] else ""
    text = f"{meta['description']} ({symbol}{meta['unit']})"
    if field.default is None and meta["unit"] == UNIT_LENGTH:
        text += "; 0 = unset"
    return text


def add_joint_properties(obj, spec: JointSpec) -> None:
    """Add the input, switch and derived properties of ``spec`` to ``obj`` with their defaults."""
    for property_name, field_name in spec.inputs:
        field = _field(spec, field_name)
        obj.addProperty(PROPERTY_TYPES[field.metadata["unit"]], property_name, spec.group, _tooltip(field))
        default = field.default
        if default is None:
            default = spec.unset_angles.get(field_name, 0.0)
        setattr(obj, property_name, default)
    if spec.limit_switch is not None:
        switch, fields = spec.limit_switch
        names = " and ".join(name for name, field in spec.inputs if field in fields)
        obj.addProperty("App::PropertyBool", switch, spec.group, f"Limit the motion with {names}; off: only the leaves stop it")
        setattr(obj, switch, False)
    if "clearance" in (field for _, field in spec.inputs):
        obj.Clearance = preferences.default_clearance()
    motion_type = PROPERTY_TYPES[spec.motion_unit]
    derived = (*spec.derived, ("RangeStart", "", motion_type), ("RangeEnd", "", motion_type))
    for property_name, attribute, property_type in derived:
        tooltip = f"derived: {attribute.replace('_', ' ')}" if attribute else "derived: end of the motion range"
        obj.addProperty(property_type, property_name, DERIVED_GROUP, tooltip)
        obj.setEditorMode(property_name, READ_ONLY)
    update_editor_modes(obj, spec)


def update_editor_modes(obj, spec: JointSpec) -> None:
    """Make the switchable angle properties read-only while their switch is off."""
    if spec.limit_switch is None:
        return
    switch, fields = spec.limit_switch
    enabled = bool(getattr(obj, switch))
    for property_name, field_name in spec.inputs:
        if field_name in fields:
            obj.setEditorMode(property_name, 0 if enabled else READ_ONLY)


def kernel_values(obj, spec: JointSpec) -> dict[str, object]:
    """Kernel field values read from the properties of ``obj`` (mm, degrees)."""
    switched_off = ()
    if spec.limit_switch is not None and not getattr(obj, spec.limit_switch[0]):
        switched_off = spec.limit_switch[1]
    values = {}
    for property_name, field_name in spec.inputs:
        value = number(getattr(obj, property_name))
        unset_by_zero = _field(spec, field_name).default is None and field_name not in spec.unset_angles
        values[field_name] = None if field_name in switched_off or (unset_by_zero and value == 0.0) else value
    return values


def kernel_joint(obj):
    """The kernel joint (Hinge, BallSocket or Slider) of a joint feature.

    Raises
    ------
    ValueError
        A property breaks a rule of the joint (kernel ``ParameterError``).
    """
    spec = obj.Proxy.spec
    return spec.kernel_type(**kernel_values(obj, spec))


def _write_derived(obj, spec: JointSpec, joint, result: JointResult) -> None:
    for property_name, attribute, _ in spec.derived:
        value = getattr(joint, attribute)
        if getattr(obj, property_name) != value:
            setattr(obj, property_name, value)
    obj.RangeStart, obj.RangeEnd = result.motion.lower, result.motion.upper


class JointFeature(StatelessProxy):
    """Proxy of a parametric joint; subclasses set :attr:`spec`."""

    spec: JointSpec

    def __init__(self, obj):
        obj.Proxy = self
        add_joint_properties(obj, self.spec)

    def onChanged(self, obj, property_name):
        if self.spec.limit_switch is not None and property_name == self.spec.limit_switch[0]:
            update_editor_modes(obj, self.spec)

    def execute(self, obj):
        try:
            joint = kernel_joint(obj)
            result = joint.build()
        except Exception as err:
            FreeCAD.Console.PrintError(f"{obj.Label}: {err}\n")
            raise
        _write_derived(obj, self.spec, joint, result)
        shape = to_part_shape(bd.Compound([result.part_a, result.part_b]))
        shape.Placement = obj.Placement
        obj.Shape = shape

    def onDocumentRestored(self, obj):
        update_editor_modes(obj, self.spec)


class HingeFeature(JointFeature):
    """Proxy of FabHinge (thesis Table 2.2)."""

    spec = HINGE_SPEC


class BallSocketFeature(JointFeature):
    """Proxy of FabBallSocket (thesis Table 2.3)."""

    spec = BALL_SOCKET_SPEC


class SliderFeature(JointFeature):
    """Proxy of FabSlider (thesis Table 2.4)."""

    spec = SLIDER_SPEC


PROXIES = {"hinge": HingeFeature, "ball_socket": BallSocketFeature, "slider": SliderFeature}
OBJECT_NAMES = {"hinge": "FabHinge", "ball_socket": "FabBallSocket", "slider": "FabSlider"}


def make_joint(doc, joint_name: str, name: str | None = None, **values):
    """Add a joint feature to ``doc``.

    Parameters
    ----------
    doc : FreeCAD.Document
    joint_name : {"hinge", "ball_socket", "slider"}
    name : str, optional
        Object name; default ``FabHinge``, ``FabBallSocket`` or ``FabSlider``.
    **values
        Property values by property name (``Radius=6``, ``LimitRotation=True``).

    The view provider is attached only when the GUI is up. The document is
    not recomputed.
    """
    if joint_name not in PROXIES:
        raise ValueError(f"joint_name = {joint_name!r}: must be one of {', '.join(PROXIES)}")
    obj = doc.addObject("Part::FeaturePython", name or OBJECT_NAMES[joint_name])
    PROXIES[joint_name](obj)
    for property_name, value in values.items():
        setattr(obj, property_name, value)
    if FreeCAD.GuiUp:
        from fabkernel_freecad import joint_gui

        joint_gui.attach_view_provider(obj.ViewObject)
    return obj


def make_hinge(doc, name: str = "FabHinge", **values):
    """Add a FabHinge; see :func:`make_joint`."""
    return make_joint(doc, "hinge", name, **values)


def make_ball_socket(doc, name: str = "FabBallSocket", **values):
    """Add a FabBallSocket; see :func:`make_joint`."""
    return make_joint(doc, "ball_socket", name, **values)


def make_slider(doc, name: str = "FabSlider", **values):
    """Add a FabSlider; see :func:`make_joint`."""
    return make_joint(doc, "slider", name, **values)


def is_joint(obj) -> bool:
    """True for a FabHinge, FabBallSocket or FabSlider."""
    return isinstance(getattr(obj, "Proxy", None), JointFeature)
