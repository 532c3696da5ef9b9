"""GRBL 1.1 G-code writer for laser mode.

Millimetres (G21), absolute (G90), ``M4`` dynamic power (the laser scales with speed and is off
when motion stops), ``G0`` travel with ``S0``, ``G1`` cuts with feed ``F`` in mm/min and power
``S`` out of the preset's ``s_max`` (GRBL ``$30``). Operations run in the table's order:
engraving, folds, hinge slots, inner cuts, outer cuts; passes repeat each path. The machine
must be in laser mode (``$32=1``); the file says so but does not change settings.
The REFERENCE layer is not written.
"""
from __future__ import annotations

from ..fabrication.operations import OUTPUT_ORDER


def _num(v: float) -> str:
    text = f"{v:.3f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def render_gcode(sheet, *, reproducible: bool = False) -> bytes:
    m = sheet.material
    lines = [f"; {sheet.title}",
             f"; material {m.name}, thickness {m.thickness:g} mm, kerf {m.kerf:g} mm ({m.kerf_compensation})",
             f"; sheet {_num(sheet.width)} x {_num(sheet.height)} mm, origin bottom-left",
             "; requires GRBL laser mode ($32=1); S scale 0..%d ($30)" % m.s_max,
             "G21", "G90", "G17", "M5", "S0"]
    for op in OUTPUT_ORDER:
        items = sheet.by_op(op)
        if not items:
            continue
        s = m.setting(op.style.laser_key)
        power = round(s.power / 100.0 * m.s_max)
        lines.append(f"; --- {op.style.layer}: {len(items)} paths, {_num(s.speed)} mm/s, {_num(s.power)} %, {s.passes} pass(es)")
        lines.append("M4 S0")
        for item in items:
            pts = item.points
            if item.closed:
                pts = list(pts) + [pts[0]]
            for _ in range(s.passes):
                x0, y0 = pts[0]
                lines.append(f"G0 X{_num(x0)} Y{_num(y0)} S0")
                first = True
                for x, y in pts[1:]:
                    if first:
                        lines.append(f"G1 X{_num(x)} Y{_num(y)} F{_num(s.feed)} S{power}")
                        first = False
                    else:
                        lines.append(f"G1 X{_num(x)} Y{_num(y)}")
        lines.append("M5 S0")
    lines += ["G0 X0 Y0 S0", "M5", "M2"]
    return ("\n".join(lines) + "\n").encode("ascii")
