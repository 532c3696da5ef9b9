"""SVG writer (svgwrite): true millimetre size with a matching viewBox, hairline strokes, one colour per operation.

One group per part and, inside it, one group per layer.

Coordinates are millimetres with y flipped (SVG's y runs down; the sheet's runs up), so a
100 mm bar measures 100 mm in any viewer that honours ``width="...mm"``. Every path is an
explicit ``M ... L ... Z`` polyline; no dash styles (laser software ignores them).
"""
from __future__ import annotations

import svgwrite

from ..fabrication.operations import CUT_ORDER, hex_colour

HAIRLINE = 0.025   # mm (about 0.001 in, read as a vector line by every cutter driver)


def _num(v: float) -> str:
    text = f"{v:.4f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def render_svg(sheet, *, reproducible: bool = False) -> bytes:
    W, H = sheet.width, sheet.height
    dwg = svgwrite.Drawing(size=(f"{_num(W)}mm", f"{_num(H)}mm"), viewBox=f"0 0 {_num(W)} {_num(H)}",
                           profile="full", debug=False)
    dwg.set_desc(title=sheet.title, desc=(f"material {sheet.material.name}; thickness {sheet.material.thickness:g} mm; "
                                          f"kerf {sheet.material.kerf:g} mm ({sheet.material.kerf_compensation}); units mm"))
    groups = {}
    for part in dict.fromkeys(it.part for it in sheet.items):
        groups[part] = dwg.add(dwg.g(id=part))
    layers, paths = {}, {}
    order = {op: i for i, op in enumerate(CUT_ORDER)}
    for item in sorted(sheet.items, key=lambda it: order[it.op]):   # stable: keeps cutting order in a layer
        key = (item.part, item.op)
        if key not in layers:
            layers[key] = groups[item.part].add(dwg.g(id=f"{item.part}-{item.op.style.layer}", fill="none",
                                                      stroke=hex_colour(item.op), stroke_width=_num(HAIRLINE)))
            # one placeholder element per layer: svgwrite's element per path costs more than the drawing
            paths[key] = []
            layers[key].add(dwg.path(d=_placeholder(len(paths) - 1)))
        d = "M" + " L".join(f"{_num(x)} {_num(H - y)}" for x, y in item.points.tolist()) + (" Z" if item.closed else "")
        paths[key].append(f'<path d="{d}" />')     # numbers and M L Z only: nothing to escape
    text = dwg.tostring()
    for k, elements in enumerate(paths.values()):
        text = text.replace(f'<path d="{_placeholder(k)}" />', "".join(elements), 1)
    return text.encode("utf-8") + b"\n"


def _placeholder(k: int) -> str:
    return f"\ue000{k}\ue000"      # a private-use character: in no title, id or number
