"""LightBurn ``.lbrn2`` writer: one CutSetting per operation with the preset's speed (mm/s),
power (%) and passes, shapes as closed or open paths. Inner cuts come before outer cuts both
by ``priority`` and by file order, and ``Optimize_InnerToOuter`` is set. The REFERENCE layer is
LightBurn's tool layer T1 (index 30, not output). With ``kerf_compensation = "software"`` the
cut layers carry ``kerf`` = kerf/2 so LightBurn offsets them; otherwise the geometry already is.

The format is not documented by LightBurn; this follows the element names of files LightBurn
writes (CutSetting children ``<name Value=""/>``, ``Shape Type="Path"`` with ``VertList``
``V{x} {y}c0x1c1x1`` and ``PrimList`` ``L{i} {j}``). Units mm, y up.
"""
from __future__ import annotations

from xml.sax.saxutils import quoteattr

from ..fabrication.operations import CUT_ORDER, OPERATIONS


def _num(v: float) -> str:
    text = f"{v:.4f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def render_lbrn2(sheet, *, reproducible: bool = False) -> bytes:
    m = sheet.material
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           '<LightBurnProject AppVersion="1.4.00" FormatVersion="1" MaterialHeight="0" MirrorX="False" MirrorY="False">',
           '    <Thumbnail Source=""/>',
           '    <UIPrefs>',
           '        <Optimize_ByLayer Value="1"/>',
           '        <Optimize_InnerToOuter Value="1"/>',
           '        <Optimize_RemoveOverlaps Value="0"/>',
           '        <Optimize_OverlapDist Value="0.025"/>',
           '    </UIPrefs>']
    used = [op for op in CUT_ORDER if any(it.op is op for it in sheet.items)]
    for op in used:
        style = OPERATIONS[op]
        if op.output:
            s = m.setting(style.laser_key)
            values = [("index", style.lightburn_index), ("name", style.layer), ("minPower", _num(s.min_power)),
                      ("maxPower", _num(s.power)), ("maxPower2", _num(s.power)), ("speed", _num(s.speed)),
                      ("numPasses", s.passes), ("priority", style.order)]
            if style.kerf_offset and m.kerf_compensation == "software":
                values.append(("kerf", _num(m.kerf / 2)))
            out.append('    <CutSetting type="Cut">')
        else:
            values = [("index", style.lightburn_index), ("name", style.layer), ("priority", style.order), ("doOutput", 0)]
            out.append('    <CutSetting type="Tool">')
        out.extend(f'        <{k} Value="{v}"/>' for k, v in values)
        out.append('    </CutSetting>')
    order = {op: i for i, op in enumerate(CUT_ORDER)}
    for item in sorted(sheet.items, key=lambda it: order[it.op]):
        pts = item.points
        verts = "".join(f"V{_num(x)} {_num(y)}c0x1c1x1" for x, y in pts)
        n = len(pts)
        prims = "".join(f"L{i} {i + 1}" for i in range(n - 1)) + (f"L{n - 1} 0" if item.closed else "")
        out.append(f'    <Shape Type="Path" CutIndex="{item.op.style.lightburn_index}">')
        out.append('        <XForm>1 0 0 1 0 0</XForm>')
        out.append(f'        <VertList>{verts}</VertList>')
        out.append(f'        <PrimList>{prims}</PrimList>')
        out.append('    </Shape>')
    notes = f"{sheet.title}; kerf {m.kerf:g} mm ({m.kerf_compensation})"
    out.append(f'    <Notes ShowOnLoad="0" Notes={quoteattr(notes)}/>')
    out.append('</LightBurnProject>')
    return ("\n".join(out) + "\n").encode("utf-8")
