"""DXF writer (ezdxf): millimetres ($INSUNITS = 4), one layer per operation, closed LWPOLYLINEs.

``version="R12"`` writes POLYLINE entities instead (for shops whose software wants R12); every
sub-path is its own entity. ``reproducible=True`` fixes the header dates and GUIDs
(``ezdxf.options.write_fixed_meta_data_for_testing``) so the bytes depend only on the geometry.
"""
from __future__ import annotations

import contextlib
import io

from ..fabrication.operations import CUT_ORDER, OPERATIONS


@contextlib.contextmanager
def _fixed_metadata(on: bool):
    import ezdxf
    old = ezdxf.options.write_fixed_meta_data_for_testing
    ezdxf.options.write_fixed_meta_data_for_testing = bool(on) or old
    try:
        yield
    finally:
        ezdxf.options.write_fixed_meta_data_for_testing = old


def render_dxf(sheet, *, reproducible: bool = False, version: str = "R2010") -> bytes:
    with _fixed_metadata(reproducible):   # also read when the document is created (its meta data)
        return _render(sheet, version)


def _render(sheet, version: str) -> bytes:
    import ezdxf
    from ezdxf import units

    doc = ezdxf.new(version, setup=False)
    doc.units = units.MM
    doc.header["$MEASUREMENT"] = 1
    doc.header["$EXTMIN"] = (0, 0, 0)
    doc.header["$EXTMAX"] = (sheet.width, sheet.height, 0)
    for op in CUT_ORDER:
        style = OPERATIONS[op]
        layer = doc.layers.add(style.layer, color=style.aci)
        if not op.output:
            layer.dxf.plot = 0
    msp = doc.modelspace()
    r12 = version.upper() == "R12"
    for item in sheet.items:
        points = [(round(float(x), 6), round(float(y), 6)) for x, y in item.points]
        attribs = {"layer": item.op.style.layer}
        if r12:
            msp.add_polyline2d(points, close=item.closed, dxfattribs=attribs)
        else:
            msp.add_lwpolyline(points, format="xy", close=item.closed, dxfattribs=attribs)
    if ezdxf.options.write_fixed_meta_data_for_testing and not r12:
        # ezdxf adds CLASS entries for the entity types in use in set order (varies with the hash
        # seed): add them now, sort them, and the write below adds nothing new
        from collections import OrderedDict
        doc.classes.add_required_classes(doc.dxfversion)
        doc.update_all()
        doc.classes.classes = OrderedDict(sorted(doc.classes.classes.items()))
    stream = io.StringIO()
    doc.write(stream)
    return stream.getvalue().encode("utf-8")
