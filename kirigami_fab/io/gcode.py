"""GRBL 1.1 G-code writer for laser mode.

Millimetres (G21), absolute (G90), ``M4`` dynamic power (the laser scales with speed and is off
when motion stops), ``G0`` travel with ``S0``, ``G1`` cuts with feed ``F`` in mm/min and power
``S`` out of the preset's ``s_max`` (GRBL ``$30``). Operations run in the table's order:
engraving, folds, hinge slots, inner cuts, outer cuts; passes repeat each path. The reference
layer (tool layer T1) is not written.

The path is :func:`kirigami_fab.fabrication.toolpath.toolpaths`: with ``--kerf-mode software``
nothing downstream compensates G-code, so the closed cut loops are offset by kerf/2 here. The
header lists the GRBL settings the job needs (``$32=1`` laser mode, ``$30`` = the S of full power,
``$110``/``$111`` at least the fastest feed, else GRBL silently runs slower) and the time estimate
with acceleration, with the constant-speed figure as its lower bound. The file does not change
the machine's settings.
"""
from __future__ import annotations

import math

from ..fabrication.toolpath import sheet_times, toolpaths


def _num(v: float) -> str:
    text = f"{v:.3f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def grbl_requirements(sheet, paths=None) -> dict:
    """The GRBL settings this sheet's job needs: {"$32": 1, "$30": s_max, "$110": min, "$111": min}."""
    m = sheet.material
    paths = toolpaths(sheet) if paths is None else paths
    fastest = max([p.feed * 60.0 for p in paths] + [m.travel_speed * 60.0])
    rate = int(math.ceil(fastest))
    return {"$32": 1, "$30": m.s_max, "$110": rate, "$111": rate}


def render_gcode(sheet, *, reproducible: bool = False) -> bytes:
    m = sheet.material
    paths = toolpaths(sheet)
    need = grbl_requirements(sheet, paths)
    est, low = sheet_times(sheet)
    if m.kerf_compensation == "software" and m.kerf > 0:
        n = sum(p.compensated for p in paths)
        kerf_line = (f"; kerf {m.kerf:g} mm, mode software: compensated HERE ({n} closed cut loops offset by kerf/2, "
                     f"outlines outward, holes inward), since nothing downstream compensates G-code")
    elif m.kerf > 0:
        kerf_line = f"; kerf {m.kerf:g} mm, mode geometry: the drawn cuts are already offset by kerf/2"
    else:
        kerf_line = "; kerf 0: no compensation"
    lines = [f"; {sheet.title}",
             f"; material {m.name}, thickness {m.thickness:g} mm",
             kerf_line,
             f"; sheet {_num(sheet.width)} x {_num(sheet.height)} mm, origin bottom-left",
             "; GRBL 1.1 settings this job needs (check with $$; this file does not change them):",
             ";   $32=1 laser mode (M4 power follows speed, off when stopped)",
             f";   $30={need['$30']} spindle max = the S value of full power in this file",
             f";   $110>={need['$110']} $111>={need['$111']} X/Y max rate, mm/min (fastest feed or travel here; "
             "lower and GRBL runs the job slower without a message)",
             f";   $120/$121 = {_num(m.acceleration)} mm/s^2 X/Y acceleration and $11 = {_num(m.junction_deviation)} mm "
             "junction deviation are what the time estimate assumes",
             f"; estimated time {est:.1f} s with acceleration (trapezoidal moves); lower bound {low:.1f} s "
             "at constant speed",
             "G21", "G90", "G17", "M5", "S0"]
    current = None
    for p in paths:
        if p.op is not current:
            if current is not None:
                lines.append("M5 S0")
            current = p.op
            s = m.setting(p.op.style.laser_key)
            count = sum(1 for q in paths if q.op is p.op)
            lines.append(f"; --- {p.op.style.layer}: {count} paths, {_num(s.speed)} mm/s, {_num(s.power)} %, "
                         f"{s.passes} pass(es)")
            lines.append("M4 S0")
            power = round(s.power / 100.0 * m.s_max)
            feed = s.feed
        points = p.points.tolist()
        for _ in range(p.passes):
            x0, y0 = points[0]
            lines.append(f"G0 X{_num(x0)} Y{_num(y0)} S0")
            first = True
            for x, y in points[1:]:
                if first:
                    lines.append(f"G1 X{_num(x)} Y{_num(y)} F{_num(feed)} S{power}")
                    first = False
                else:
                    lines.append(f"G1 X{_num(x)} Y{_num(y)}")
    if current is not None:
        lines.append("M5 S0")
    lines += ["G0 X0 Y0 S0", "M5", "M2"]
    return ("\n".join(lines) + "\n").encode("ascii")
