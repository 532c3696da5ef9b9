"""Every format read back by a second, independent reader and compared with the manifest.

DXF: dxfgrabber (not ezdxf, which wrote it). SVG: rsvg-convert (librsvg) renders it, svgelements
measures it (svgwrite wrote it). .lbrn2: ElementTree and a parser of VertList/PrimList written
here. G-code: tests/io/grbl_grammar.py, a strict checker of GRBL 1.1's grammar. Each compares
layers, colours, lengths and extents with manifest.json (and the formats with each other).
"""
from __future__ import annotations

import json
import re
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from external_tools import required_tool

from kirigami_fab.io.export import export_sheets
from kirigami_fab.fabrication.materials import load_material
from kirigami_fab.fabrication.operations import CUT_ORDER, LIGHTBURN_PALETTE, OPERATIONS, OUTPUT_ORDER, Operation
from kirigami_fab.testing import flat_box_kirigami

from grbl_grammar import check as grbl_check

BY_LAYER = {OPERATIONS[op].layer: op for op in CUT_ORDER}
BY_INDEX = {OPERATIONS[op].lightburn_index: op for op in CUT_ORDER}
LENGTH_TOL = 0.01        # mm: files carry 1e-6 (DXF) to 1e-4 (SVG, lbrn2) mm coordinates, the manifest 1e-3


@pytest.fixture(scope="module", params=["plywood1.5", "plywood1.5-software", "paper300gsm"])
def job(request, tmp_path_factory):
    material = load_material(request.param.replace("-software", ""))
    if request.param.endswith("-software"):
        material = material.with_options(kerf_compensation="software")
    out = tmp_path_factory.mktemp(request.param) / "out"
    manifest = export_sheets(flat_box_kirigami(2, 2, kind="B"), material, out,
                             formats="dxf,dxf-r12,svg,lbrn2,gcode", reproducible=True, preview=False)
    assert json.loads((out / "manifest.json").read_text()) == manifest
    return out, manifest, material


def _sheets(job):
    out, manifest, material = job
    for info in manifest["sheets"]:
        yield out, info, material, f"sheet-{info['index']:02d}"


def _polyline_length(points, closed):
    p = np.asarray(points, dtype=float)[:, :2]
    if closed:
        p = np.vstack([p, p[:1]])
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


def _dxf_read(path):
    import dxfgrabber
    dwg = dxfgrabber.readfile(str(path))
    by_layer = {}
    for e in dwg.entities:
        by_layer.setdefault(e.layer, []).append(e)
    return dwg, by_layer


# --------------------------------------------------------------------------------------- DXF
@pytest.mark.parametrize("suffix", ["dxf", "r12.dxf"])
def test_dxf_read_by_dxfgrabber_matches_the_manifest(job, suffix):
    for out, info, _material, stem in _sheets(job):
        dwg, by_layer = _dxf_read(out / f"{stem}.{suffix}")
        r12 = suffix == "r12.dxf"
        assert dwg.dxfversion == ("AC1009" if r12 else "AC1024")
        if not r12:
            assert dwg.header["$INSUNITS"] == 4
        pts = np.vstack([np.asarray(list(e.points))[:, :2] for es in by_layer.values() for e in es])
        assert dwg.header["$EXTMIN"][:2] == pytest.approx(pts.min(axis=0), abs=1e-6)
        assert dwg.header["$EXTMAX"][:2] == pytest.approx(pts.max(axis=0), abs=1e-6)
        assert dwg.header["$LIMMAX"][:2] == pytest.approx(_sheet_size(out, stem))
        assert set(by_layer) == {OPERATIONS[op].layer for op in CUT_ORDER if _on_sheet(info, op)}
        for layer, entities in by_layer.items():
            style = OPERATIONS[BY_LAYER[layer]]
            assert dwg.layers.get(layer).color == style.aci
            assert {e.color for e in entities} == {style.aci}
            if not r12:
                assert {e.true_color for e in entities} == {style.true_color}
                assert all(LIGHTBURN_PALETTE[style.lightburn_index] == _rgb(e.true_color) for e in entities)
            if BY_LAYER[layer].output:
                total = sum(_polyline_length(list(e.points), e.is_closed) for e in entities)
                assert total == pytest.approx(info["lengths_mm"][layer], abs=LENGTH_TOL), layer
        assert all(e.is_closed for e in by_layer.get("CUT_OUTER", []))


def _rgb(value):
    return (value >> 16) & 255, (value >> 8) & 255, value & 255


def _sheet_size(out, stem):
    root = ET.parse(out / f"{stem}.svg").getroot()
    return tuple(float(v) for v in root.get("viewBox").split()[2:])


def _on_sheet(info, op):
    return op is Operation.REFERENCE or op.style.layer in info["lengths_mm"]


# --------------------------------------------------------------------------------------- SVG
def _rsvg():
    return required_tool("rsvg-convert", "scripts/setup.sh --freecad installs it (Debian librsvg2-bin)")


def test_svg_rendered_by_librsvg_at_true_size_in_every_layer_colour(job, tmp_path):
    from PIL import Image
    exe = _rsvg()
    css = tmp_path / "thick.css"
    css.write_text("path { stroke-width: 1.2 !important; }\n")      # mm: hairlines made visible, colours exact
    dpi = 48
    for out, info, _material, stem in _sheets(job):
        png = tmp_path / f"{stem}.png"
        subprocess.run([exe, "--dpi-x", str(dpi), "--dpi-y", str(dpi), "--stylesheet", str(css), "-b", "white",
                        "-o", str(png), str(out / f"{stem}.svg")], check=True, capture_output=True, timeout=120)
        W, H = _sheet_size(out, stem)
        img = np.asarray(Image.open(png).convert("RGB"))
        assert img.shape[1] == round(W / 25.4 * dpi) and img.shape[0] == round(H / 25.4 * dpi)   # true mm size
        colours = {tuple(c) for c in np.unique(img.reshape(-1, 3), axis=0)}
        for op in CUT_ORDER:
            if _on_sheet(info, op):
                assert OPERATIONS[op].rgb in colours, op
        # drawn extents (mm, y up) agree with the DXF header within the stroke and a pixel
        ink = np.argwhere((img != 255).any(axis=2))
        px = 25.4 / dpi
        lo = np.array([ink[:, 1].min() * px, H - (ink[:, 0].max() + 1) * px])
        hi = np.array([(ink[:, 1].max() + 1) * px, H - ink[:, 0].min() * px])
        dwg, _ = _dxf_read(out / f"{stem}.dxf")
        assert lo == pytest.approx(dwg.header["$EXTMIN"][:2], abs=0.6 + 2 * px)
        assert hi == pytest.approx(dwg.header["$EXTMAX"][:2], abs=0.6 + 2 * px)


def test_svg_measured_by_svgelements_matches_the_manifest(job):
    from svgelements import SVG, Group, Path
    for out, info, _material, stem in _sheets(job):
        svg = SVG.parse(str(out / f"{stem}.svg"), ppi=25.4)
        W, H = _sheet_size(out, stem)
        assert (svg.width, svg.height) == pytest.approx((W, H))
        totals, colours = {}, {}
        for group in svg.elements(lambda e: isinstance(e, Group) and (e.id or "").count("-") == 1):
            layer = group.id.split("-", 1)[1]
            for p in group.select(lambda e: isinstance(e, Path)):
                totals[layer] = totals.get(layer, 0.0) + p.length()
                colours.setdefault(layer, set()).add(p.stroke.hex)
        assert set(totals) == {OPERATIONS[op].layer for op in CUT_ORDER if _on_sheet(info, op)}
        for layer, total in totals.items():
            assert colours[layer] == {OPERATIONS[BY_LAYER[layer]].hex}
            if BY_LAYER[layer].output:
                assert total == pytest.approx(info["lengths_mm"][layer], abs=LENGTH_TOL), layer


# --------------------------------------------------------------------------------------- lbrn2
def test_lbrn2_structure_and_geometry_match_the_manifest_and_the_dxf(job):
    for out, info, material, stem in _sheets(job):
        root = ET.parse(out / f"{stem}.lbrn2").getroot()
        settings = {int(cs.find("index").get("Value")): cs for cs in root.findall("CutSetting")}
        totals, pts = {}, []
        for shape in root.findall("Shape"):
            verts = np.array([(float(a), float(b)) for a, b in
                              re.findall(r"V(-?[\d.]+) (-?[\d.]+)", shape.find("VertList").text)])
            prims = [(int(a), int(b)) for a, b in re.findall(r"L(\d+) (\d+)", shape.find("PrimList").text)]
            index = int(shape.get("CutIndex"))
            assert index in settings
            totals[index] = totals.get(index, 0.0) + sum(float(np.linalg.norm(verts[b] - verts[a])) for a, b in prims)
            pts.append(verts)
        pts = np.vstack(pts)
        dwg, by_layer = _dxf_read(out / f"{stem}.dxf")
        assert pts.min(axis=0) == pytest.approx(dwg.header["$EXTMIN"][:2], abs=1e-4)
        assert pts.max(axis=0) == pytest.approx(dwg.header["$EXTMAX"][:2], abs=1e-4)
        for index, total in totals.items():
            op = BY_INDEX[index]
            # colour by index: LightBurn's palette colour is the DXF's true colour of the same layer
            assert {e.true_color for e in by_layer[op.style.layer]} == {op.style.true_color}
            assert len(root.findall(f"Shape[@CutIndex='{index}']")) == len(by_layer[op.style.layer])
            if op.output:
                s = material.setting(op.style.laser_key)
                cs = settings[index]
                assert float(cs.find("speed").get("Value")) == pytest.approx(s.speed)
                assert total == pytest.approx(info["lengths_mm"][op.style.layer], abs=LENGTH_TOL)
            else:
                assert settings[index].get("type") == "Tool"


# --------------------------------------------------------------------------------------- G-code
def test_gcode_passes_grbl_grammar_and_matches_the_manifest(job):
    for out, info, material, stem in _sheets(job):
        text = (out / f"{stem}.gcode").read_text(encoding="ascii")
        run = grbl_check(text, material.s_max)
        need = info["grbl_settings"]
        assert f"$30={need['$30']}" in run.settings_comment and "$32=1" in run.settings_comment
        rates = [int(v) for v in re.findall(r"\$11[01]>=(\d+)", run.settings_comment)]
        assert rates == [need["$110"], need["$111"]] and min(rates) >= run.max_feed       # the job runs at its feed
        assert run.sections == [op.style.layer for op in OUTPUT_ORDER if op.style.layer in info["lengths_mm"]]
        assert "T1_REFERENCE_NO_OUTPUT" not in text
        assert run.cut_mm == pytest.approx(sum(info["toolpath_lengths_mm"].values()), abs=0.5)
        for layer, length in info["toolpath_lengths_mm"].items():
            assert run.cut_by_section[layer] == pytest.approx(length, abs=0.5)
        assert run.travel_mm == pytest.approx(info["travel_mm"], abs=0.5)
        lit = np.array(run.lit_points)
        W, H = _sheet_size(out, stem)
        assert lit.min() >= 0 and lit[:, 0].max() <= W and lit[:, 1].max() <= H
        m = re.search(r"estimated time ([\d.]+) s with acceleration .*; lower bound ([\d.]+) s", text)
        assert m and float(m.group(1)) == pytest.approx(info["seconds"], abs=0.051)
        assert float(m.group(2)) == pytest.approx(info["seconds_lower_bound"], abs=0.051)
        if material.kerf_compensation == "geometry":      # the laser runs exactly the drawn paths
            for layer, length in info["lengths_mm"].items():
                passes = material.setting(BY_LAYER[layer].style.laser_key).passes
                assert run.cut_by_section[layer] == pytest.approx(length * passes, abs=0.5)


def test_gcode_cut_loops_are_kerf_compensated_in_both_kerf_modes(job):
    """Geometry mode: the G-code runs the drawn (already offset) loops. Software mode: nothing
    downstream compensates G-code, so its loops lie kerf/2 outside the drawn outlines and kerf/2
    inside the drawn holes (the drawn loops read from the DXF by dxfgrabber)."""
    import shapely
    for out, _info, material, stem in _sheets(job):
        run = grbl_check((out / f"{stem}.gcode").read_text(encoding="ascii"), material.s_max)
        _, by_layer = _dxf_read(out / f"{stem}.dxf")
        offset = material.kerf / 2 if material.kerf_compensation == "software" else 0.0
        for op, sign in ((Operation.CUT_OUTER, 1.0), (Operation.CUT_INNER, -1.0)):
            loops = [shapely.Polygon(np.asarray(list(e.points))[:, :2]) for e in by_layer.get(op.style.layer, [])
                     if e.is_closed]
            runs = [shapely.LineString(pts) for section, pts, _ in run.runs if section == op.style.layer]
            for drawn in loops:
                expected = shapely.buffer(drawn, sign * offset, quad_segs=4, join_style="round") if offset else drawn
                if expected.is_empty or expected.geom_type != "Polygon":
                    continue
                best = min(shapely.hausdorff_distance(r, expected.exterior) for r in runs)
                assert best < 1e-3, (op, best)
                if offset:   # and on the right side: outlines grow, holes shrink
                    match = min(runs, key=lambda r: shapely.hausdorff_distance(r, expected.exterior))
                    grown = shapely.Polygon(match.coords)
                    assert (grown.area > drawn.area) if sign > 0 else (grown.area < drawn.area)


@pytest.mark.parametrize("bad, error", [
    ("G21\nG90\nG1 X1 Y1 S10\nM5\n", "error 22"),              # G1 before any feed
    ("G21\nG90\nG0 G1 X1 Y1 F100\nM5\n", "error 21"),          # two motion words
    ("G21\nG90\nG1 X1 X2 F100\nM5\n", "error 25"),             # repeated word
    ("G21\nG90\nG1 X1e3 F100\nM5\n", "error"),                  # no exponents in GRBL numbers
    ("G21\nG90\nG1 X" + "1" * 80 + " F100\nM5\n", "error 11"),  # longer than GRBL's line buffer
    ("G21\nG90\nM4 S500\nG0 X1 Y1\nM5\n", "laser armed"),
    ("G21\nG90\nM4\nG1 X1 Y1 F100 S2000\nM5\n", "exceeds $30"),
    ("G1 X1 Y1 F100\nM5\n", "before G21"),
])
def test_grbl_checker_rejects_what_grbl_rejects(bad, error):
    from grbl_grammar import GrblError
    with pytest.raises(GrblError, match=re.escape(error)):
        grbl_check(bad, 1000)


def test_manifest_labels_the_constant_speed_figure_as_lower_bound(job):
    _, manifest, material = job
    assert manifest["estimated_job_seconds"] >= manifest["estimated_job_seconds_lower_bound"] > 0
    assert manifest["time_estimate"]["acceleration_mm_s2"] == material.acceleration
    assert "lower bound" in manifest["time_estimate"]["model"]
    for info in manifest["sheets"]:
        assert info["seconds"] >= info["seconds_lower_bound"]
