<?xml version="1.0" encoding="UTF-8" standalone="no" ?>
<!-- Addon Manager metadata for installs of this repository (FreeCAD 1.x); the workbench is the
     freecad_workbench/ subdirectory, whose own package.xml serves a local install. -->
<package format="1" xmlns="https://wiki.freecad.org/Package_Metadata">
  <name>FabKernel</name>
  <description>Print-in-place joints (hinge, ball-and-socket, slider) as parametric features, joined to your parts with the printer's clearance; built by the fabkernel geometry kernel.</description>
  <version>0.1.0</version>
  <date>2026-12-14</date>
  <maintainer email="maintainers@users.noreply.fabkernel.example">fabkernel developers</maintainer>
  <license>LGPL-2.1-or-later</license>
  <icon>freecad_workbench/Resources/icons/FabKernel.svg</icon>
  <freecadmin>0.20.0</freecadmin>
  <pythonmin>3.11</pythonmin>
  <depend type="python">build123d</depend>
  <depend type="python">numpy</depend>
  <depend type="python">scipy</depend>
  <depend type="python">trimesh</depend>
  <depend type="python">manifold3d</depend>
  <depend type="python">networkx</depend>
  <depend type="python">lxml</depend>
  <depend type="python">numba</depend>
  <depend type="python">pytetwild</depend>
  <depend type="python">pyvista</depend>
  <depend type="python">clarabel</depend>
  <depend type="python">adobe-lagrange</depend>
  <content>
    <workbench>
      <classname>FabKernelWorkbench</classname>
      <name>FabKernel</name>
      <subdirectory>freecad_workbench</subdirectory>
      <description>Parametric print-in-place joints and their attachment to parts.</description>
      <icon>freecad_workbench/Resources/icons/FabKernel.svg</icon>
      <tag>3D printing</tag>
      <tag>joints</tag>
      <tag>print-in-place</tag>
    </workbench>
  </content>
</package>
