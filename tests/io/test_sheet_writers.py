"""Read-back tests of the sheet writers (DXF, SVG, LightBurn, G-code) and golden files."""
from __future__ import annotations

import io
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from kirigami_fab.fabrication.operations import CUT_ORDER, OPERATIONS, Operation
from kirigami_fab.fabrication.sheets import build_layout
from kirigami_fab.io.registry import WRITERS
from kirigami_fab.testing import assert_matches_golden, flat_box_kirigami

GOLDEN = Path(__file__).resolve().parents[1] / "golden"


@pytest.fixture(scope="module", params=["paper300gsm", "plywood1.5"])
def sheet(request):
    return build_layout(flat_box_kirigami(2, 2, kind="B"), request.param).sheets[0]


def test_dxf_audits_clean_with_mm_units_layers_and_closed_cuts(sheet):
    import ezdxf
    for version in ("R2010", "R12"):
        data = WRITERS["dxf" if version == "R2010" else "dxf-r12"].render(sheet, reproducible=True)
        doc = ezdxf.read(io.StringIO(data.decode()))
        auditor = doc.audit()
        assert len(auditor.errors) == 0
        if version != "R12":             # R12 has no $INSUNITS; its coordinates are mm all the same
            assert doc.header["$INSUNITS"] == 4
        for op in CUT_ORDER:
            if sheet.by_op(op):
                assert doc.layers.get(OPERATIONS[op].layer).dxf.color == OPERATIONS[op].aci
        kind = "LWPOLYLINE" if version == "R2010" else "POLYLINE"
        entities = list(doc.modelspace().query(kind))
        assert len(entities) == len(sheet.items)
        for e, item in zip(entities, sheet.items, strict=False):
            assert e.dxf.layer == item.op.style.layer
            assert (e.closed if kind == "LWPOLYLINE" else e.is_closed) == item.closed
            pts = np.array([(p[0], p[1]) for p in (e.get_points("xy") if kind == "LWPOLYLINE" else e.points())])
            assert np.allclose(pts, item.points, atol=1e-6)
        for e in entities:
            if e.dxf.layer.startswith("CUT_"):
                assert e.closed if kind == "LWPOLYLINE" else e.is_closed


def test_svg_true_mm_scale_and_renders(sheet, tmp_path):
    import cairosvg
    from svgelements import SVG, Path as SPath
    data = WRITERS["svg"].render(sheet, reproducible=True)
    svg = SVG.parse(io.BytesIO(data), ppi=25.4)        # 1 user unit = 1 mm at 25.4 px per inch
    assert svg.width == pytest.approx(sheet.width) and svg.height == pytest.approx(sheet.height)
    paths = [e for e in svg.elements() if isinstance(e, SPath)]
    assert len(paths) == len(sheet.items)
    ref = [p for p in paths if p.stroke is not None and p.stroke.hex == OPERATIONS[Operation.REFERENCE].hex]
    bar = ref[0].bbox()
    assert bar[2] - bar[0] == pytest.approx(100.0, abs=1e-3)      # the 100 mm reference bar is 100 mm
    root = ET.fromstring(data)
    assert root.get("width") == f"{sheet.width:g}mm" and root.get("viewBox") == f"0 0 {sheet.width:g} {sheet.height:g}"
    groups = root.findall("{http://www.w3.org/2000/svg}g")
    assert {g.get("id") for g in groups} == set(dict.fromkeys(it.part for it in sheet.items))
    for p in root.iter("{http://www.w3.org/2000/svg}path"):
        assert "dasharray" not in ET.tostring(p).decode()
    # closed cut loops end with Z
    for g in root.iter("{http://www.w3.org/2000/svg}g"):
        if g.get("id", "").endswith(("CUT_OUTER", "CUT_INNER")):
            assert all(p.get("d").endswith("Z") for p in g)
    png = tmp_path / "sheet.png"
    cairosvg.svg2png(bytestring=data, write_to=str(png), dpi=96)
    from PIL import Image
    img = Image.open(png)
    assert img.size == (round(sheet.width / 25.4 * 96), round(sheet.height / 25.4 * 96))
    assert np.asarray(img.convert("RGBA"))[..., 3].max() > 0          # something was drawn


def test_lightburn_cut_settings_and_inner_before_outer(sheet):
    data = WRITERS["lbrn2"].render(sheet, reproducible=True)
    root = ET.fromstring(data)
    assert root.tag == "LightBurnProject"
    settings = {int(cs.find("index").get("Value")): cs for cs in root.findall("CutSetting")}
    m = sheet.material
    for op in CUT_ORDER:
        if not sheet.by_op(op):
            continue
        cs = settings[OPERATIONS[op].lightburn_index]
        assert cs.find("name").get("Value") == OPERATIONS[op].lightburn_name
        if op.output:
            s = m.setting(OPERATIONS[op].laser_key)
            assert float(cs.find("speed").get("Value")) == pytest.approx(s.speed)
            assert float(cs.find("maxPower").get("Value")) == pytest.approx(s.power)
            assert int(cs.find("numPasses").get("Value")) == s.passes
        else:
            assert cs.get("type") == "Tool" and OPERATIONS[op].tool_layer
    shapes = root.findall("Shape")
    assert len(shapes) == len(sheet.items)
    idx = [int(s.get("CutIndex")) for s in shapes]
    inner, outer = OPERATIONS[Operation.CUT_INNER].lightburn_index, OPERATIONS[Operation.CUT_OUTER].lightburn_index
    if inner in idx:
        assert max(i for i, c in enumerate(idx) if c == inner) < min(i for i, c in enumerate(idx) if c == outer)
    assert int(settings[inner].find("priority").get("Value")) < int(settings[outer].find("priority").get("Value")) if inner in settings else True
    for s in shapes:
        verts = re.findall(r"V([-\d.]+) ([-\d.]+)", s.find("VertList").text)
        prims = re.findall(r"L(\d+) (\d+)", s.find("PrimList").text)
        assert all(int(a) < len(verts) and int(b) < len(verts) for a, b in prims)
        closed = prims and prims[-1][1] == "0"
        assert len(prims) == (len(verts) if closed else len(verts) - 1)


def test_gcode_laser_mode_feeds_and_order(sheet):
    text = WRITERS["gcode"].render(sheet, reproducible=True).decode()
    lines = [l for l in text.splitlines() if l and not l.startswith(";")]
    assert "G21" in lines and "G90" in lines and "M4 S0" in lines and not any(l.startswith("M3") for l in lines)
    m = sheet.material
    feeds = {float(x) for x in re.findall(r"F([\d.]+)", text)}
    assert feeds <= {m.setting(op.style.laser_key).feed for op in CUT_ORDER if op.output}
    assert all(" S0" in l for l in lines if l.startswith("G0 X"))            # never fire while travelling
    xy = np.array([(float(a), float(b)) for a, b in re.findall(r"X([-\d.]+) Y([-\d.]+)", text)])
    assert xy.min() >= 0 and xy[:, 0].max() <= sheet.width and xy[:, 1].max() <= sheet.height
    sections = re.findall(r"; --- (\w+):", text)
    order = [OPERATIONS[Operation(s)].order for s in sections]
    assert order == sorted(order) and "REFERENCE" not in sections
    if "CUT_INNER" in sections:
        assert sections.index("CUT_INNER") < sections.index("CUT_OUTER")
    # every path is written once: one G0 per path and pass
    n_paths = sum(m.setting(it.op.style.laser_key).passes for it in sheet.items if it.op.output)
    assert sum(1 for l in lines if l.startswith("G0 X")) == n_paths + 1     # + the return to the origin


@pytest.mark.parametrize("fmt", ["dxf", "dxf-r12", "svg", "lbrn2", "gcode"])
def test_reproducible_output_is_byte_identical(sheet, fmt):
    a = WRITERS[fmt].render(sheet, reproducible=True)
    b = WRITERS[fmt].render(build_layout(flat_box_kirigami(2, 2, kind="B"), sheet.material).sheets[0], reproducible=True)
    assert a == b


@pytest.mark.parametrize("material", ["paper300gsm", "plywood1.5"])
@pytest.mark.parametrize("fmt", ["dxf", "svg", "lbrn2", "gcode"])
def test_golden_files(material, fmt):
    sheet = build_layout(flat_box_kirigami(2, 2, kind="B"), material).sheets[0]
    data = WRITERS[fmt].render(sheet, reproducible=True)
    path = GOLDEN / f"box2x2-B-{material}.{WRITERS[fmt].extension}"
    assert_matches_golden(data, path)


def test_no_orphaned_golden_files():
    expected = {f"box2x2-B-{m}.{WRITERS[f].extension}" for m in ("paper300gsm", "plywood1.5")
                for f in ("dxf", "svg", "lbrn2", "gcode")}
    present = {p.name for p in GOLDEN.iterdir() if p.name.startswith("box2x2-")}
    assert present == expected


def _svg_through_svgwrite_elements(sheet) -> bytes:
    """The reference: one svgwrite element per path (the writer's former path)."""
    import svgwrite

    from kirigami_fab.fabrication.operations import CUT_ORDER, hex_colour
    from kirigami_fab.io.svg import HAIRLINE, _num

    W, H = sheet.width, sheet.height
    dwg = svgwrite.Drawing(size=(f"{_num(W)}mm", f"{_num(H)}mm"), viewBox=f"0 0 {_num(W)} {_num(H)}",
                           profile="full", debug=False)
    dwg.set_desc(title=sheet.title, desc=(f"material {sheet.material.name}; thickness {sheet.material.thickness:g} mm; "
                                          f"kerf {sheet.material.kerf:g} mm ({sheet.material.kerf_compensation}); units mm"))
    groups = {part: dwg.add(dwg.g(id=part)) for part in dict.fromkeys(it.part for it in sheet.items)}
    layers = {}
    order = {op: i for i, op in enumerate(CUT_ORDER)}
    for item in sorted(sheet.items, key=lambda it: order[it.op]):
        key = (item.part, item.op)
        if key not in layers:
            layers[key] = groups[item.part].add(dwg.g(id=f"{item.part}-{item.op.style.layer}", fill="none",
                                                      stroke=hex_colour(item.op), stroke_width=_num(HAIRLINE)))
        d = "M" + " L".join(f"{_num(x)} {_num(H - y)}" for x, y in item.points) + (" Z" if item.closed else "")
        layers[key].add(dwg.path(d=d))
    return dwg.tostring().encode("utf-8") + b"\n"


@pytest.mark.parametrize("material", ["paper300gsm", "plywood1.5", "cardboard1"])
def test_svg_paths_written_as_text_equal_svgwrite_elements(material):
    for sheet in build_layout(flat_box_kirigami(3, 3, kind="B"), material).sheets:
        assert WRITERS["svg"].render(sheet, reproducible=True) == _svg_through_svgwrite_elements(sheet)


def test_the_sheet_is_planned_once_and_both_estimates_print_that_plan(sheet):
    from kirigami_fab.fabrication.toolpath import constant_speed_time, motion_time, sheet_times, toolpaths
    from kirigami_fab.io.export import job_estimate

    m, paths = sheet.material, toolpaths(sheet)
    planned = (motion_time(paths, m.travel_speed, m.acceleration, m.junction_deviation),
               constant_speed_time(paths, m.travel_speed))
    assert sheet_times(sheet) == planned and sheet_times(sheet) is sheet_times(sheet)
    estimate = job_estimate(sheet)
    assert (estimate["seconds"], estimate["seconds_lower_bound"]) == (round(planned[0], 1), round(planned[1], 1))
    header = WRITERS["gcode"].render(sheet, reproducible=True).decode()
    assert f"; estimated time {planned[0]:.1f} s with acceleration" in header
    assert f"lower bound {planned[1]:.1f} s" in header


def test_svg_text_escapes_titles_and_names_as_svgwrite_does():
    import dataclasses

    sheet = build_layout(flat_box_kirigami(2, 2, kind="B"), "paper300gsm").sheets[0]
    odd = dataclasses.replace(sheet, title='a & b <c> "d"\tend',
                              items=tuple(dataclasses.replace(it, part=f'{it.part}&"<x>') for it in sheet.items))
    text = WRITERS["svg"].render(odd, reproducible=True)
    assert text == _svg_through_svgwrite_elements(odd)
    assert b"<title>a &amp; b &lt;c&gt;" in text
