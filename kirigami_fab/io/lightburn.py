"""LightBurn ``.lbrn2`` writer, structured the way LightBurn 1.7-2.0 writes its own files.

LightBurn does not document the format. The structure follows files that LightBurn itself saved
(see ``tests/data/lightburn/README.md`` for the reference and what was compared):

- root ``LightBurnProject`` with ``AppVersion DeviceName FormatVersion MaterialHeight MirrorX MirrorY``;
- ``Thumbnail Source=`` a base64 PNG of the sheet, then ``VariableText`` (Start, End, Current,
  Increment, AutoAdvance) and ``UIPrefs`` with LightBurn's 14 ``Optimize_*`` keys in its order,
  optimising by priority (``Optimize_ByLayer=0``, ``Optimize_ByPriority=1``) and inner to outer;
- one ``CutSetting`` per operation on the sheet, ``index`` and ``name`` first (the LightBurn
  layer name, C00..C29), both power pairs (``minPower/maxPower``, ``minPower2/maxPower2``), speed in
  mm/s, passes and ``priority`` numbered 0..n-1 in cutting order; the reference bar's layer is the
  tool layer ``T1`` (index 30, ``type="Tool"``: LightBurn never sends it to the laser), last;
- shapes ``Shape Type="Path" CutIndex VertID PrimID`` with ``XForm``, ``VertList``
  (``V{x} {y}c0x1c1x1``) and ``PrimList`` (``L{i} {j}``); every shape has its own VertID/PrimID (a
  shape repeating an earlier id would reuse that shape's lists); then ``Notes``.

With ``kerf_compensation = "software"`` the cut layers carry ``kerf`` = kerf/2 so LightBurn offsets
them; otherwise the geometry already is. Units mm, y up.
"""
from __future__ import annotations

import base64
import io
from xml.sax.saxutils import quoteattr

import numpy as np
from PIL import Image, ImageDraw

from ..fabrication.operations import CUT_ORDER, OPERATIONS

#: the LightBurn version whose files this writer's structure follows
APP_VERSION = "2.0.04"
#: LightBurn's optimisation settings, in the order LightBurn writes them
UI_PREFS: tuple[tuple[str, str], ...] = (
    ("Optimize_ByLayer", "0"), ("Optimize_ByGroup", "-1"), ("Optimize_ByPriority", "1"),
    ("Optimize_WhichDirection", "0"), ("Optimize_InnerToOuter", "1"), ("Optimize_ByDirection", "0"),
    ("Optimize_ReduceTravel", "1"), ("Optimize_HideBacklash", "0"), ("Optimize_ReduceDirChanges", "0"),
    ("Optimize_ChooseCorners", "0"), ("Optimize_AllowReverse", "1"), ("Optimize_RemoveOverlaps", "0"),
    ("Optimize_OptimalEntryPoint", "1"), ("Optimize_OverlapDist", "0.025"),
)
VARIABLE_TEXT: tuple[tuple[str, str], ...] = (
    ("Start", "0"), ("End", "999"), ("Current", "0"), ("Increment", "1"), ("AutoAdvance", "0"))
THUMBNAIL_PX = 256


def _num(v: float) -> str:
    text = f"{v:.4f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def thumbnail_png(sheet, size: int = THUMBNAIL_PX) -> bytes:
    """A ``size`` x ``size`` RGBA PNG of the sheet's drawing.

    Every path in its layer's palette colour on white, cropped to the drawing and scaled to fit
    (LightBurn's own thumbnails are cropped to the art).
    """
    img = Image.new("RGBA", (size, size), (0, 0, 0, 0))
    draw = ImageDraw.Draw(img)
    pts_all = np.vstack([it.points for it in sheet.items]) if sheet.items else np.array([[0.0, 0.0], [sheet.width, sheet.height]])
    lo, hi = pts_all.min(axis=0), pts_all.max(axis=0)
    W, H = max(float(hi[0] - lo[0]), 1e-6), max(float(hi[1] - lo[1]), 1e-6)
    scale = (size - 5) / max(W, H)
    ox, oy = (size - 1 - W * scale) / 2, (size - 1 - H * scale) / 2
    draw.rectangle([ox - 2, oy - 2, ox + W * scale + 2, oy + H * scale + 2], fill=(255, 255, 255, 255))
    tx = lambda x: ox + (float(x) - lo[0]) * scale   # noqa: E731
    ty = lambda y: oy + (float(hi[1]) - float(y)) * scale   # noqa: E731
    order = {op: i for i, op in enumerate(CUT_ORDER)}
    for item in sorted(sheet.items, key=lambda it: order[it.op]):
        pts = [(tx(x), ty(y)) for x, y in item.points.tolist()]
        if item.closed:
            pts.append(pts[0])
        if len(pts) >= 2:
            draw.line(pts, fill=(*item.op.style.rgb, 255), width=1)
    out = io.BytesIO()
    img.save(out, format="PNG", optimize=False)
    return out.getvalue()


def _setting_lines(op, priority: int, m) -> list[str]:
    style = OPERATIONS[op]
    if style.tool_layer:
        values = [("index", style.lightburn_index), ("name", style.lightburn_name), ("priority", priority)]
        kind = "Tool"
    else:
        s = m.setting(style.laser_key)
        values = [("index", style.lightburn_index), ("name", style.lightburn_name),
                  ("minPower", _num(s.min_power)), ("maxPower", _num(s.power)),
                  ("minPower2", _num(s.min_power)), ("maxPower2", _num(s.power)), ("speed", _num(s.speed))]
        if style.kerf_offset and m.kerf_compensation == "software":
            values.append(("kerf", _num(m.kerf / 2)))
        values += [("numPasses", s.passes), ("priority", priority)]
        kind = "Cut"
    return ([f'    <CutSetting type="{kind}">'] + [f'        <{k} Value="{v}"/>' for k, v in values]
            + ['    </CutSetting>'])


def render_lbrn2(sheet, *, reproducible: bool = False) -> bytes:
    m = sheet.material
    thumb = base64.b64encode(thumbnail_png(sheet)).decode("ascii")
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f'<LightBurnProject AppVersion="{APP_VERSION}" DeviceName="" FormatVersion="1" MaterialHeight="0" '
           'MirrorX="False" MirrorY="False">',
           f'    <Thumbnail Source="{thumb}"/>',
           '    <VariableText>', *(f'        <{k} Value="{v}"/>' for k, v in VARIABLE_TEXT), '    </VariableText>',
           '    <UIPrefs>', *(f'        <{k} Value="{v}"/>' for k, v in UI_PREFS), '    </UIPrefs>']
    used = [op for op in CUT_ORDER if any(it.op is op for it in sheet.items)]
    used.sort(key=lambda op: (OPERATIONS[op].tool_layer, OPERATIONS[op].order))   # tool layers last
    for priority, op in enumerate(used):
        out += _setting_lines(op, priority, m)
    order = {op: i for i, op in enumerate(used)}
    for shape_id, item in enumerate(sorted(sheet.items, key=lambda it: order[it.op]), start=1):
        pts = item.points
        verts = "".join(f"V{_num(x)} {_num(y)}c0x1c1x1" for x, y in pts.tolist())
        n = len(pts)
        prims = "".join(f"L{i} {i + 1}" for i in range(n - 1)) + (f"L{n - 1} 0" if item.closed else "")
        out.append(f'    <Shape Type="Path" CutIndex="{item.op.style.lightburn_index}" VertID="{shape_id}" '
                   f'PrimID="{shape_id}">')
        out.append('        <XForm>1 0 0 1 0 0</XForm>')
        out.append(f'        <VertList>{verts}</VertList>')
        out.append(f'        <PrimList>{prims}</PrimList>')
        out.append('    </Shape>')
    layers = "; ".join(f"{OPERATIONS[op].lightburn_name} = {OPERATIONS[op].layer}" for op in used)
    notes = f"{sheet.title}; kerf {m.kerf:g} mm ({m.kerf_compensation}); layers: {layers}"
    out.append(f'    <Notes ShowOnLoad="0" Notes={quoteattr(notes)}/>')
    out.append('</LightBurnProject>')
    return ("\n".join(out) + "\n").encode("utf-8")
