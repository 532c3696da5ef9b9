"""View providers (GUI only): icons, face colours by kind, tree children, edit = task panel."""
from __future__ import annotations

import FreeCAD
import FreeCADGui

import kirigami_wb_locator


def _apply_face_colors(doc_name: str, name: str, kinds):
    import kirigami_wb_shapes

    try:
        obj = FreeCAD.getDocument(doc_name).getObject(name)
    except NameError:                 # the document was closed meanwhile
        return
    if obj is None or getattr(obj, "ViewObject", None) is None:
        return
    shape = obj.Shape
    if kinds and not shape.isNull() and len(shape.Faces) == len(kinds):
        obj.ViewObject.DiffuseColor = kirigami_wb_shapes.face_colors(kinds)


def _color_faces(obj, kinds):
    """Colour the faces by kind now and once more after FreeCAD has rebuilt the scene graph.

    FreeCAD 0.20 resets the rendered colours after updateData while keeping DiffuseColor.
    """
    from PySide import QtCore

    doc_name, name, kinds = obj.Document.Name, obj.Name, list(kinds)
    _apply_face_colors(doc_name, name, kinds)
    QtCore.QTimer.singleShot(0, lambda: _apply_face_colors(doc_name, name, kinds))


class _ViewProviderBase:
    ICON = "Kirigami"

    def __init__(self, vobj):
        vobj.Proxy = self
        self.Object = vobj.Object

    def attach(self, vobj):
        self.Object = vobj.Object

    def getIcon(self):
        return kirigami_wb_locator.icon(self.ICON)

    def updateData(self, obj, prop):
        if prop in ("Shape", "FaceKinds") and getattr(obj, "ViewObject", None) is not None:
            _color_faces(obj, self.face_kinds(obj))

    def face_kinds(self, obj):
        return []

    def onChanged(self, vobj, prop):
        pass

    def dumps(self):
        return None

    def loads(self, state):
        return None

    __getstate__ = dumps
    __setstate__ = loads


class ViewProviderKirigami(_ViewProviderBase):
    ICON = "Kirigami"

    def face_kinds(self, obj):
        return list(getattr(obj, "FaceKinds", []))

    def claimChildren(self):
        import kirigami_wb_feature

        child = kirigami_wb_feature.unfolding_of(self.Object)
        return [child] if child is not None else []

    def setEdit(self, vobj, mode=0):
        if mode != 0:
            return None
        import kirigami_wb_taskpanels

        kirigami_wb_taskpanels.show(kirigami_wb_taskpanels.KirigamiTaskPanel(vobj.Object))
        return True

    def unsetEdit(self, vobj, mode=0):
        if mode != 0:
            return None
        import kirigami_wb_taskpanels

        kirigami_wb_taskpanels._close()
        return True

    def doubleClicked(self, vobj):
        FreeCADGui.ActiveDocument.setEdit(vobj.Object.Name, 0)
        return True

    def setupContextMenu(self, vobj, menu):
        from PySide import QtGui

        action = QtGui.QAction("Edit kirigami", menu)
        action.triggered.connect(lambda: FreeCADGui.ActiveDocument.setEdit(vobj.Object.Name, 0))
        menu.addAction(action)


class ViewProviderUnfolding(_ViewProviderBase):
    ICON = "Unfolding"

    def face_kinds(self, obj):
        parent = getattr(obj, "Kirigami", None)
        return list(getattr(parent, "FaceKinds", [])) if parent is not None else []
