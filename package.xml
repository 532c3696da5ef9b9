<?xml version="1.0" encoding="UTF-8" standalone="no" ?>
<package format="1" xmlns="https://wiki.freecad.org/Package_Metadata">
  <name>KirigamiFab</name>
  <description>Design, solve and export freeform box kirigami (Jiang et al., ACM TOG 2020): a parametric Kirigami object from a quad mesh, a face or a built-in surface, its unfolding, a folding slider, laser-cutter sheets (DXF, SVG, LightBurn, G-code) and thick STEP plates.</description>
  <version>0.1.0</version>
  <date>2026-12-13</date>
  <maintainer>kirigami_fab developers</maintainer>
  <license>MIT</license>
  <icon>freecad_workbench/icons/KirigamiWorkbench.svg</icon>
  <content>
    <workbench>
      <name>KirigamiFab</name>
      <classname>KirigamiWorkbench</classname>
      <subdirectory>./freecad_workbench</subdirectory>
      <icon>icons/KirigamiWorkbench.svg</icon>
      <freecadmin>0.20.0</freecadmin>
      <tag>kirigami</tag>
      <tag>laser cutting</tag>
      <tag>sheet</tag>
      <tag>fabrication</tag>
      <!-- no <depend>: FreeCAD 0.20's Addon Manager reads it as other addons. The Python
           dependencies come from the repository's .venv (bash scripts/setup.sh), see
           freecad_workbench/kirigami_wb_locator.py -->
    </workbench>
  </content>
</package>
