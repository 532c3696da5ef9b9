"""Run inside FreeCAD (``freecadcmd fc_read_dxf.py``) by tests/io/test_dxf_freecad.py: import each
DXF of KIRIGAMI_DXF_IN (os.pathsep-separated) with FreeCAD's own DXF importer (Import.readDXF,
layers grouped), and write per layer: edge count, total length, wires rebuilt from the edges and
how many are closed, and the bounding box, as JSON to KIRIGAMI_JSON_OUT. freecadcmd exits 0 after
an uncaught exception, so the script ends with os._exit(status)."""
import json
import os
import traceback

status = 1
try:
    import FreeCAD
    import Import
    import Part

    FreeCAD.ParamGet("User parameter:BaseApp/Preferences/Mod/Draft").SetBool("groupLayers", True)
    result = {}
    for path in os.environ["KIRIGAMI_DXF_IN"].split(os.pathsep):
        doc = FreeCAD.newDocument("dxf")
        Import.readDXF(path, doc.Name, False)
        doc.recompute()
        layers = {}
        for obj in doc.Objects:
            if not hasattr(obj, "Shape") or obj.Shape.isNull():
                continue
            edges = obj.Shape.Edges
            wires = [Part.Wire(group) for group in Part.sortEdges(edges)] if edges else []
            box = obj.Shape.BoundBox
            layers[obj.Label] = {"edges": len(edges), "length": obj.Shape.Length, "wires": len(wires),
                                 "closed_wires": sum(1 for w in wires if w.isClosed()),
                                 "bbox": [box.XMin, box.YMin, box.XMax, box.YMax]}
        result[path] = layers
        FreeCAD.closeDocument(doc.Name)
    with open(os.environ["KIRIGAMI_JSON_OUT"], "w") as f:
        json.dump(result, f)
    status = 0
except Exception:
    traceback.print_exc()
os._exit(status)
