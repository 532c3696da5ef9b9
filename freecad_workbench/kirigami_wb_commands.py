"""The workbench's commands (GUI only), registered with FreeCADGui.addCommand on import.

KirigamiFab_Create        a Kirigami from the selected mesh / face(s) / shell, or from a
                          built-in surface when nothing suitable is selected; opens its panel
KirigamiFab_ShowUnfolding the flat unfolding of the selected Kirigami (created once, then shown)
KirigamiFab_Fold          slider and animation from flat to folded
KirigamiFab_ExportSheets  laser sheets (DXF, SVG, LightBurn, G-code) like `kirigami-fab export`
KirigamiFab_ExportStep    thick plates as STEP (folded.step, flat.step)
KirigamiFab_OpenReport    report.html of the selected kirigami, opened in the system browser
"""
from __future__ import annotations

import FreeCAD
import FreeCADGui

import kirigami_wb_feature
import kirigami_wb_locator

COMMANDS = ("KirigamiFab_Create", "KirigamiFab_ShowUnfolding", "KirigamiFab_Fold",
            "KirigamiFab_ExportSheets", "KirigamiFab_ExportStep", "KirigamiFab_OpenReport")


def selected_kirigami():
    """The selected Kirigami object (an Unfolding selects its Kirigami), or None."""
    for obj in FreeCADGui.Selection.getSelection():
        if kirigami_wb_feature.is_kirigami(obj):
            return obj
        if kirigami_wb_feature.is_unfolding(obj) and kirigami_wb_feature.is_kirigami(obj.Kirigami):
            return obj.Kirigami
    return None


def selected_base():
    """(object, subelement names) of a selected mesh, face(s) or shape with faces, or (None, ())."""
    for sel in FreeCADGui.Selection.getSelectionEx():
        obj = sel.Object
        if kirigami_wb_feature.is_kirigami(obj) or kirigami_wb_feature.is_unfolding(obj):
            continue
        if obj.isDerivedFrom("Mesh::Feature"):
            return obj, ()
        faces = tuple(name for name in sel.SubElementNames if name.startswith("Face"))
        if faces:
            return obj, faces
        shape = getattr(obj, "Shape", None)
        if shape is not None and not shape.isNull() and shape.Faces:
            return obj, ()
    return None, ()


class _Command:
    ICON, MENU, TIP, ACCEL = "", "", "", ""

    def GetResources(self):
        resources = {"Pixmap": kirigami_wb_locator.icon(self.ICON), "MenuText": self.MENU, "ToolTip": self.TIP}
        if self.ACCEL:
            resources["Accel"] = self.ACCEL
        return resources


class CreateKirigami(_Command):
    ICON, MENU = "Create", "Create kirigami"
    TIP = ("Box kirigami of the selected quad mesh, face or shell of quads (or of a built-in surface "
           "when nothing is selected); opens the parameters")

    def IsActive(self):
        return FreeCAD.ActiveDocument is not None

    def Activated(self):
        import kirigami_wb_taskpanels

        doc = FreeCAD.ActiveDocument
        base, subs = selected_base()
        doc.openTransaction("Create kirigami")
        obj = kirigami_wb_feature.make_kirigami(doc, base=base, subelements=subs)
        doc.recompute()
        FreeCADGui.Selection.clearSelection()
        FreeCADGui.Selection.addSelection(obj)
        if FreeCADGui.ActiveDocument.ActiveView is not None and hasattr(FreeCADGui.ActiveDocument.ActiveView, "fitAll"):
            FreeCADGui.ActiveDocument.ActiveView.fitAll()
        kirigami_wb_taskpanels.show(kirigami_wb_taskpanels.KirigamiTaskPanel(obj, created=True))


class ShowUnfolding(_Command):
    ICON, MENU = "Unfolding", "Show unfolding"
    TIP = "Lay the unfolding (the sheet to cut) flat beside the selected kirigami"

    def IsActive(self):
        return selected_kirigami() is not None

    def Activated(self):
        obj = selected_kirigami()
        doc = obj.Document
        existing = kirigami_wb_feature.unfolding_of(obj)
        if existing is not None:
            existing.ViewObject.Visibility = True
            return
        doc.openTransaction("Show unfolding")
        kirigami_wb_feature.make_unfolding(obj)
        doc.commitTransaction()
        doc.recompute()
        FreeCADGui.ActiveDocument.ActiveView.fitAll()


class Fold(_Command):
    ICON, MENU = "Fold", "Fold"
    TIP = "Slide the selected kirigami from flat to folded, or play the folding"

    def IsActive(self):
        return selected_kirigami() is not None

    def Activated(self):
        import kirigami_wb_taskpanels

        kirigami_wb_taskpanels.show(kirigami_wb_taskpanels.FoldTaskPanel(selected_kirigami()))


class ExportSheets(_Command):
    ICON, MENU = "ExportSheets", "Export sheets"
    TIP = "Write laser-cutter sheets (DXF, SVG, LightBurn, G-code) of the selected kirigami for a material"

    def IsActive(self):
        return selected_kirigami() is not None

    def Activated(self):
        import kirigami_wb_taskpanels

        kirigami_wb_taskpanels.show(kirigami_wb_taskpanels.ExportSheetsTaskPanel(selected_kirigami()))


class ExportStep(_Command):
    ICON, MENU = "ExportStep", "Export STEP"
    TIP = "Write the selected kirigami as thick plates of its material: folded.step and flat.step"

    def IsActive(self):
        return selected_kirigami() is not None

    def Activated(self):
        import kirigami_wb_taskpanels

        kirigami_wb_taskpanels.show(kirigami_wb_taskpanels.ExportStepTaskPanel(selected_kirigami()))


def open_in_browser(path: str) -> bool:
    """Open a local file with the system's browser (Qt's QDesktopServices)."""
    from PySide import QtCore, QtGui

    return bool(QtGui.QDesktopServices.openUrl(QtCore.QUrl.fromLocalFile(path)))


class OpenReport(_Command):
    ICON, MENU = "OpenReport", "Open report"
    TIP = ("Write report.html of the selected kirigami (3D fold slider, errors, faces at fault, sheets for its "
           "material, assembly guide) and open it in the browser")

    def IsActive(self):
        return selected_kirigami() is not None

    def Activated(self):
        import kirigami_wb_export
        from kirigami_fab.errors import KirigamiError

        obj = selected_kirigami()
        try:
            path = kirigami_wb_export.write_report(obj)
        except KirigamiError as exc:
            FreeCAD.Console.PrintError(f"{obj.Label}: {exc}\n")
            return
        FreeCAD.Console.PrintMessage(f"{obj.Label}: report written to {path}\n")
        if not open_in_browser(path):
            FreeCAD.Console.PrintWarning(f"no browser could open {path}; open it by hand\n")


for _name, _command in zip(COMMANDS, (CreateKirigami(), ShowUnfolding(), Fold(), ExportSheets(), ExportStep(),
                                      OpenReport()), strict=False):
    FreeCADGui.addCommand(_name, _command)
