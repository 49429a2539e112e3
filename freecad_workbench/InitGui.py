# fabkernel workbench, Gui side: runs when the FreeCAD GUI starts.
# Registers the FabKernel workbench; its commands load when it is first activated.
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
        import os

        import fabkernel_freecad

        workbench_dir = os.path.dirname(os.path.dirname(os.path.abspath(fabkernel_freecad.__file__)))
        self.__class__.Icon = os.path.join(workbench_dir, "Resources", "icons", "FabKernel.svg")

    def Initialize(self):
        import FreeCADGui
        from fabkernel_freecad import environment

        environment.check_kernel()  # before the Gui modules, which import the kernel: says how to install it
        from fabkernel_freecad import castability_gui, castable_gui, commands_gui, joint_gui, mold_box_gui, shell_ribs_gui

        joint_gui.register_commands()
        commands_gui.register_commands()
        castability_gui.register_commands()
        mold_box_gui.register_commands()
        castable_gui.register_commands()
        shell_ribs_gui.register_commands()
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
        FreeCADGui.addIcon("preferences-fabkernel", joint_gui.icon_path("FabKernel"))
        FreeCADGui.addPreferencePage(joint_gui.resource_path("ui", "preferences.ui"), "FabKernel")

    def GetClassName(self):
        return "Gui::PythonWorkbench"


FreeCADGui.addWorkbench(FabKernelWorkbench())
