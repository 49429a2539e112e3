# fabkernel workbench, App side: runs when FreeCAD (GUI or freecadcmd) starts.
# Puts the kernel's environment ahead of Debian's dist-packages.
# SPDX-License-Identifier: LGPL-2.1-or-later
import FreeCAD

from fabkernel_freecad import environment

environment.activate()
FreeCAD.addExportType("fabkernel joints, print in place (*.stl)", "fabkernel_freecad.print_export")
