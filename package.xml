<?xml version="1.0" encoding="UTF-8" standalone="no" ?>
<!-- Addon Manager metadata (https://wiki.freecad.org/Package_Metadata) for installs of this repository;
     the workbench is its freecad_workbench/ subdirectory, whose own package.xml serves a local install.
     The package's <icon> is relative to the repository root, a content item's to its <subdirectory>.
     Python dependencies carry pyproject.toml's bounds; optional="true" marks the extras (deform: pytetwild,
     pyvista; ribs: clarabel, adobe-lagrange). The Addon Manager installs only allow-listed packages:
     the others must be installed with pip (see the README's FreeCAD section). -->
<package format="1" xmlns="https://wiki.freecad.org/Package_Metadata">
  <name>FabKernel</name>
  <description>Print-in-place joints (hinge, ball-and-socket, slider) as parametric features, joined to your parts with the printer's clearance; castability analysis, castable deformation and two-piece molds; rib reinforcement of shells. Built by the fabkernel geometry kernel.</description>
  <version>0.1.0</version>
  <date>2026-12-14</date>
  <maintainer email="maintainers@users.noreply.fabkernel.example">fabkernel developers</maintainer>
  <license file="LICENSE">LGPL-2.1-or-later</license>
  <url type="repository" branch="main">https://github.com/fabkernel/fabkernel</url>
  <url type="readme">https://github.com/fabkernel/fabkernel/raw/main/README.md</url>
  <url type="bugtracker">https://github.com/fabkernel/fabkernel/issues</url>
  <icon>freecad_workbench/Resources/icons/FabKernel.svg</icon>
  <freecadmin>0.20.0</freecadmin>
  <pythonmin>3.11</pythonmin>
  <depend type="python" version_gte="0.12" version_lt="0.14">build123d</depend>
  <depend type="python" version_gte="1.26">numpy</depend>
  <depend type="python" version_gte="1.11">scipy</depend>
  <depend type="python" version_gte="4.0">trimesh</depend>
  <depend type="python" version_gte="3.0">manifold3d</depend>
  <depend type="python" version_gte="3.0">networkx</depend>
  <depend type="python" version_gte="5.0">lxml</depend>
  <depend type="python" version_gte="0.61">numba</depend>
  <depend type="python" version_gte="3.8">matplotlib</depend>
  <depend type="python" optional="true" version_gte="0.4.2" version_lt="0.5">pytetwild</depend>
  <depend type="python" optional="true" version_gte="0.48">pyvista</depend>
  <depend type="python" optional="true" version_gte="0.11">clarabel</depend>
  <depend type="python" optional="true" version_gte="6.49">adobe-lagrange</depend>
  <content>
    <workbench>
      <classname>FabKernelWorkbench</classname>
      <name>FabKernel</name>
      <subdirectory>freecad_workbench</subdirectory>
      <description>Print-in-place joints and their attachment to parts; castability, castable deformation and two-piece molds; rib reinforcement of shells.</description>
      <icon>Resources/icons/FabKernel.svg</icon>
      <tag>3D printing</tag>
      <tag>joints</tag>
      <tag>print-in-place</tag>
      <tag>mold</tag>
      <tag>casting</tag>
      <tag>ribs</tag>
    </workbench>
  </content>
</package>
