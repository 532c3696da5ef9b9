"""DXF writer (ezdxf): millimetres, one layer per operation, closed LWPOLYLINEs.

Each layer and entity carries its operation's LightBurn palette colour as true colour (group code
420) and the nearest AutoCAD colour index (:mod:`kirigami_fab.fabrication.operations`); the
reference layer is not plotted. The header holds the real drawing extents ($EXTMIN/$EXTMAX, the
bounding box of the entities) and the sheet as limits ($LIMMIN/$LIMMAX), so viewers that zoom to
the header show the sheet.

``version="R12"`` writes POLYLINE entities instead (for shops whose software wants R12); every
sub-path is its own entity. R12 has no units variable and no true colour: its first line is a
comment saying the units are millimetres, and colours are colour indices only. The one warning
about that is the exporter's (:func:`kirigami_fab.io.export.export_sheets`), once per export.
``reproducible=True`` fixes the header dates and GUIDs (``ezdxf.options.write_fixed_meta_data_for_testing``)
so the bytes depend only on the geometry.
"""
from __future__ import annotations

import contextlib
import io
import logging
from collections import OrderedDict
from itertools import repeat

import ezdxf
import numpy as np
from ezdxf import units

from ..fabrication.operations import CUT_ORDER, OPERATIONS

#: the first line of an R12 file (group code 999 is a DXF comment)
R12_UNITS_COMMENT = "kirigami_fab: units millimetres (DXF R12 has no $INSUNITS)"


@contextlib.contextmanager
def _fixed_metadata(on: bool):
    old = ezdxf.options.write_fixed_meta_data_for_testing
    ezdxf.options.write_fixed_meta_data_for_testing = bool(on) or old
    try:
        yield
    finally:
        ezdxf.options.write_fixed_meta_data_for_testing = old


@contextlib.contextmanager
def _quiet_ezdxf(on: bool):
    log = logging.getLogger("ezdxf")
    old = log.level
    if on:
        log.setLevel(logging.ERROR)
    try:
        yield
    finally:
        log.setLevel(old)


def render_dxf(sheet, *, reproducible: bool = False, version: str = "R2010") -> bytes:
    with _fixed_metadata(reproducible):   # also read when the document is created (its meta data)
        return _render(sheet, version)


def drawing_extents(sheet) -> tuple[tuple[float, float], tuple[float, float]]:
    """((xmin, ymin), (xmax, ymax)) of everything on the sheet, as the DXF writes it."""
    if not sheet.items:
        return (0.0, 0.0), (float(sheet.width), float(sheet.height))
    pts = np.round(np.vstack([it.points for it in sheet.items]), 6)     # elementwise: as item by item
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    return (float(lo[0]), float(lo[1])), (float(hi[0]), float(hi[1]))


def _render(sheet, version: str) -> bytes:
    r12 = version.upper() == "R12"
    with _quiet_ezdxf(r12):   # ezdxf.new warns that R12 has no $INSUNITS: the exporter says so once
        doc = ezdxf.new(version, setup=False, units=units.MM)
    msp = doc.modelspace()
    lo, hi = drawing_extents(sheet)
    msp.reset_extents((lo[0], lo[1], 0.0), (hi[0], hi[1], 0.0))
    msp.reset_limits((0.0, 0.0), (float(sheet.width), float(sheet.height)))
    for op in CUT_ORDER:
        style = OPERATIONS[op]
        layer = doc.layers.add(style.layer, color=style.aci)
        if not r12:
            layer.dxf.true_color = style.true_color
        if not op.output:
            layer.dxf.plot = 0
    entities = ""
    if r12:
        for item in sheet.items:
            style = item.op.style
            msp.add_polyline2d(_rounded_points(item.points), close=item.closed,
                               dxfattribs={"layer": style.layer, "color": style.aci})
    else:
        entities = _lwpolylines(sheet.items, doc.entitydb, msp.layout_key)
    if ezdxf.options.write_fixed_meta_data_for_testing and not r12:
        # ezdxf adds CLASS entries for the entity types in use in set order (varies with the hash
        # seed): add them now, sort them, and the write below adds nothing new
        doc.classes.add_required_classes(doc.dxfversion)
        doc.update_all()
        doc.classes.classes = OrderedDict(sorted(doc.classes.classes.items()))
    stream = io.StringIO()
    if r12:
        stream.write(f"999\n{R12_UNITS_COMMENT}\n")
    doc.write(stream)
    text = stream.getvalue()
    if entities:
        head, sep, tail = text.partition(_ENTITIES_HEADER)
        text = head + sep + entities + tail
    return text.encode("utf-8")


_ENTITIES_HEADER = "  0\nSECTION\n  2\nENTITIES\n"


def _rounded_points(points: np.ndarray) -> list[tuple[float, float]]:
    return [(round(x, 6), round(y, 6)) for x, y in np.asarray(points, dtype=np.float64).tolist()]


def _lwpolylines(items, entitydb, owner: str) -> str:
    """The LWPOLYLINE entities of ``items`` as ezdxf writes them (same tags, handles, number format).

    Written as text: ezdxf's entity objects cost about a millisecond per polyline. Handles are
    taken from the document's entity database in item order, as ``add_lwpolyline`` would, so the
    objects ezdxf creates afterwards keep their handles. The text goes into the (otherwise empty)
    ENTITIES section.
    """
    out, op, layer_tags = [], None, ""
    for item in items:
        if item.op is not op:          # the items come grouped by operation: its tags once per group
            op, style = item.op, item.op.style
            layer_tags = (f"\n330\n{owner}\n100\nAcDbEntity\n  8\n{style.layer}\n 62\n{style.aci}\n"
                          f"420\n{style.true_color}\n100\nAcDbPolyline\n 90\n")
        handle = entitydb.next_handle()
        coordinates = _flat_rounded(item.points)
        if not coordinates:      # ezdxf skips a polyline without vertices, after giving it a handle
            continue
        count = len(coordinates) // 2
        out.append(f"  0\nLWPOLYLINE\n  5\n{handle}{layer_tags}{count}\n 70\n{1 if item.closed else 0}\n")
        out.append(_VERTEX_TAGS * count % tuple(coordinates))
    return "".join(out)


_VERTEX_TAGS = " 10\n%r\n 20\n%r\n"       # %r is repr, as ezdxf writes a float


def _flat_rounded(points: np.ndarray) -> list[float]:
    """x0, y0, x1, ... each as :func:`_rounded_points` rounds it (Python's round, not numpy's)."""
    return list(map(round, np.asarray(points, dtype=np.float64).ravel().tolist(), repeat(6)))
