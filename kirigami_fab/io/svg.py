"""SVG writer: true millimetre size with a matching viewBox, hairline strokes, one colour per operation.

One group per part and, inside it, one group per layer.

Coordinates are millimetres with y flipped (SVG's y runs down; the sheet's runs up), so a
100 mm bar measures 100 mm in any viewer that honours ``width="...mm"``. Every path is an
explicit ``M ... L ... Z`` polyline; no dash styles (laser software ignores them).

The document is written as text, byte for byte what svgwrite writes for the same elements
(attributes in name order, ElementTree's escaping; a test compares the two): svgwrite's import and
element tree cost more than the drawing.
"""
from __future__ import annotations

from ..fabrication.operations import CUT_ORDER, hex_colour

HAIRLINE = 0.025   # mm (about 0.001 in, read as a vector line by every cutter driver)


def _num(v: float) -> str:
    text = f"{v:.4f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def render_svg(sheet, *, reproducible: bool = False) -> bytes:
    W, H = sheet.width, sheet.height
    m = sheet.material
    desc = f"material {m.name}; thickness {m.thickness:g} mm; kerf {m.kerf:g} mm ({m.kerf_compensation}); units mm"
    parts: dict = {part: {} for part in dict.fromkeys(it.part for it in sheet.items)}   # part -> op -> paths
    order = {op: i for i, op in enumerate(CUT_ORDER)}
    for item in sorted(sheet.items, key=lambda it: order[it.op]):   # stable: keeps cutting order in a layer
        d = "M" + " L".join(f"{_num(x)} {_num(H - y)}" for x, y in item.points.tolist()) + (" Z" if item.closed else "")
        parts[item.part].setdefault(item.op, []).append(f'<path d="{d}" />')     # numbers and M L Z only
    out = [f'<svg baseProfile="full" height="{_num(H)}mm" version="1.1" viewBox="0 0 {_num(W)} {_num(H)}" '
           f'width="{_num(W)}mm" xmlns="http://www.w3.org/2000/svg" xmlns:ev="http://www.w3.org/2001/xml-events" '
           f'xmlns:xlink="http://www.w3.org/1999/xlink"><title>{_text(sheet.title)}</title>'
           f'<desc>{_text(desc)}</desc><defs />']
    for part, layers in parts.items():
        out.append(f'<g id="{_attribute(part)}">')
        for op, paths in layers.items():
            out.append(f'<g fill="none" id="{_attribute(f"{part}-{op.style.layer}")}" stroke="{_attribute(hex_colour(op))}" '
                       f'stroke-width="{_num(HAIRLINE)}">')
            out.extend(paths)
            out.append("</g>")
        out.append("</g>")
    out.append("</svg>\n")
    return "".join(out).encode("utf-8")


def _text(text: str) -> str:
    """Character data escaped as ElementTree escapes it."""
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def _attribute(text: str) -> str:
    """An attribute value escaped as ElementTree escapes it."""
    return (_text(text).replace('"', "&quot;").replace("\r", "&#13;").replace("\n", "&#10;")
            .replace("\t", "&#09;"))
