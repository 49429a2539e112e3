# fabkernel workbench, Gui side: runs when the FreeCAD GUI starts.
# Registers the FabKernel workbench; its commands load when it is first activated, each on its own:
# a command whose Python packages are missing says which and how to install them.
# FreeCAD runs this file with exec() and no __file__: names defined here are not
# visible inside the methods, so each method imports what it needs.
# SPDX-License-Identifier: LGPL-2.1-or-later
import FreeCADGui


class FabKernelWorkbench(FreeCADGui.Workbench):
    """FabKernel: print-in-place joints and their attachment to parts; castability, making shapes castable, two-piece molds; rib reinforcement of shells."""

    MenuText = "FabKernel"
    ToolTip = (
        "Print-in-place joints (hinge, ball and socket, slider) as parametric features, "
        "joined to your parts with the printer's clearance (mm); castability analysis of meshes "
        "and solids for two-piece molds, their deformation until they are castable, and the two-piece mold boxes themselves; shells reinforced with stress-optimal ribs"
    )

    def __init__(self):
        from fabkernel_freecad import common_gui

        self.__class__.Icon = common_gui.icon_path("FabKernel")

    def Initialize(self):
        import FreeCADGui

        from fabkernel_freecad import command_registry_gui, common_gui, environment

        environment.check_kernel()  # the kernel itself must be there; a missing package only disables its commands
        command_registry_gui.register_commands()
        commands = [
            "FabKernel_Hinge",
            "FabKernel_BallSocket",
            "FabKernel_Slider",
            "Separator",
            "FabKernel_AttachHinge",
            "FabKernel_AttachBallSocket",
            "FabKernel_AttachSlider",
            "Separator",
            "FabKernel_SplitBodies",
            "FabKernel_ExportForPrint",
            "Separator",
            "FabKernel_AnalyzeCastability",
            "FabKernel_TwoPieceMold",
            "FabKernel_MakeCastable",
            "Separator",
            "FabKernel_ReinforceShell",
        ]
        self.appendToolbar("FabKernel", commands)
        self.appendMenu("FabKernel", commands)
        FreeCADGui.addIcon("preferences-fabkernel", common_gui.icon_path("FabKernel"))
        FreeCADGui.addPreferencePage(common_gui.resource_path("ui", "preferences.ui"), "FabKernel")

    def GetClassName(self):
        return "Gui::PythonWorkbench"


FreeCADGui.addWorkbench(FabKernelWorkbench())
