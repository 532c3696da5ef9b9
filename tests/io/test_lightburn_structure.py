"""Our .lbrn2 against the structure of files LightBurn itself writes (tests/data/lightburn/)."""
from __future__ import annotations

import base64
import io
import json
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from kirigami_fab.fabrication.operations import CUT_ORDER, OPERATIONS, Operation
from kirigami_fab.fabrication.sheets import build_layout
from kirigami_fab.io.registry import WRITERS
from kirigami_fab.testing import flat_box_kirigami

REFERENCE = json.loads((Path(__file__).resolve().parents[1] / "data" / "lightburn" / "lightburn-2.0.04-structure.json")
                       .read_text(encoding="utf-8"))


@pytest.fixture(scope="module", params=["paper300gsm", "plywood1.5", "plywood1.5-software"])
def project(request):
    from kirigami_fab.fabrication.materials import load_material
    name = request.param.replace("-software", "")
    material = load_material(name)
    if request.param.endswith("-software"):
        material = material.with_options(kerf_compensation="software")
    sheet = build_layout(flat_box_kirigami(2, 2, kind="B"), material).sheets[0]
    return sheet, ET.fromstring(WRITERS["lbrn2"].render(sheet, reproducible=True))


def _is_subsequence_in_order(names, reference_order):
    """The names that the reference also has appear in the reference's relative order."""
    shared = [n for n in names if n in reference_order]
    return shared == sorted(shared, key=reference_order.index)


def test_root_attributes_as_lightburn_writes_them(project):
    _, root = project
    assert root.tag == REFERENCE["root"]["tag"]
    assert list(root.attrib) == REFERENCE["root"]["attributes"]
    assert root.get("FormatVersion") == REFERENCE["root"]["FormatVersion"]


def test_top_level_elements_in_lightburn_order(project):
    _, root = project
    tags = [c.tag for c in root]
    order = REFERENCE["top_level_order"]
    assert set(tags) == set(order)                          # every element LightBurn writes, nothing else
    collapsed = [t for i, t in enumerate(tags) if i == 0 or t != tags[i - 1]]
    assert collapsed == order                                # in its order, repeated ones contiguous
    assert tags[-1] == "Notes" and tags.count("Notes") == 1


def test_variable_text_and_ui_prefs_are_lightburns_full_sets(project):
    _, root = project
    vt = [(c.tag, c.get("Value")) for c in root.find("VariableText")]
    assert vt == [tuple(p) for p in REFERENCE["VariableText"]]
    prefs = [(c.tag, c.get("Value")) for c in root.find("UIPrefs")]
    assert prefs == [tuple(p) for p in REFERENCE["UIPrefs"]]
    assert sum(1 for k, _ in prefs if k.startswith("Optimize_")) == 14
    assert dict(prefs)["Optimize_ByLayer"] == "0" and dict(prefs)["Optimize_ByPriority"] == "1"


def test_thumbnail_is_a_png_of_the_sheet_like_lightburns(project):
    from PIL import Image
    sheet, root = project
    thumb = root.find("Thumbnail")
    assert list(thumb.attrib) == [REFERENCE["thumbnail"]["attribute"]]
    png = base64.b64decode(thumb.get("Source"), validate=True)
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert png[24] == REFERENCE["thumbnail"]["png_bit_depth"] and png[25] == REFERENCE["thumbnail"]["png_colour_type"]
    img = Image.open(io.BytesIO(png))
    assert img.size == (REFERENCE["thumbnail"]["png_width"], REFERENCE["thumbnail"]["png_height"])
    colours = {c[:3] for _, c in img.convert("RGBA").getcolors(maxcolors=1 << 16) if c[3] == 255}
    for op in CUT_ORDER:                                  # every operation on the sheet is drawn in its colour
        if sheet.by_op(op):
            assert OPERATIONS[op].rgb in colours, op


def test_cut_settings_structure_priorities_and_power_pairs(project):
    sheet, root = project
    ref = REFERENCE["CutSetting"]
    settings = root.findall("CutSetting")
    used = [op for op in CUT_ORDER if sheet.by_op(op)]
    assert len(settings) == len(used)
    assert [int(cs.find("priority").get("Value")) for cs in settings] == list(range(len(settings)))
    for cs in settings:
        assert list(cs.attrib) == ref["attributes"] and cs.get("type") in ref["types"]
        names = [c.tag for c in cs]
        assert names[:2] == ref["first_children"]
        assert all(list(c.attrib) == ref["child_attributes"] for c in cs)
        assert _is_subsequence_in_order(names, ref["child_order"]), names
        assert len(names) == len(set(names))
        index = int(cs.find("index").get("Value"))
        expected_name = "T1" if index == 30 else f"C{index:02d}"
        assert cs.find("name").get("Value") == expected_name
        if cs.get("type") == "Cut":
            pairs = {n: float(cs.find(n).get("Value")) for n in ("minPower", "maxPower", "minPower2", "maxPower2")}
            assert pairs["minPower"] <= pairs["maxPower"] and pairs["minPower2"] <= pairs["maxPower2"]
    by_index = {int(cs.find("index").get("Value")): cs for cs in settings}
    tool = by_index[OPERATIONS[Operation.REFERENCE].lightburn_index]
    assert tool.get("type") == "Tool" and tool.find("name").get("Value") == "T1"
    assert int(tool.find("priority").get("Value")) == len(settings) - 1            # after every output layer
    inner, outer = (by_index.get(OPERATIONS[o].lightburn_index) for o in (Operation.CUT_INNER, Operation.CUT_OUTER))
    if inner is not None:
        assert int(inner.find("priority").get("Value")) < int(outer.find("priority").get("Value"))
    kerf = {cs.find("kerf").get("Value") for cs in settings if cs.find("kerf") is not None}
    if sheet.material.kerf_compensation == "software":
        assert kerf == {f"{sheet.material.kerf / 2:g}"}
    else:
        assert kerf == set()


def test_path_shapes_structure_and_ids(project):
    _, root = project
    ref = REFERENCE["Shape_Path"]
    shapes = root.findall("Shape")
    assert shapes and all(s.get("Type") == "Path" for s in shapes)
    for s in shapes:
        assert list(s.attrib)[:2] == ref["attributes_in_order"] and list(s.attrib)[2:] == ["VertID", "PrimID"]
        assert [c.tag for c in s] == ref["children"]
        assert len(s.find("XForm").text.split()) == ref["xform_numbers"]
        verts = re.findall(r"V(-?[\d.]+) (-?[\d.]+)c0x1c1x1", s.find("VertList").text)
        assert "".join(f"V{x} {y}c0x1c1x1" for x, y in verts) == s.find("VertList").text
        prims = re.findall(r"L(\d+) (\d+)", s.find("PrimList").text)
        assert "".join(f"L{a} {b}" for a, b in prims) == s.find("PrimList").text
        assert all(int(a) < len(verts) and int(b) < len(verts) for a, b in prims)
    vert_ids = [s.get("VertID") for s in shapes]
    assert len(set(vert_ids)) == len(vert_ids) and [s.get("PrimID") for s in shapes] == vert_ids
    settings = {cs.find("index").get("Value") for cs in root.findall("CutSetting")}
    assert {s.get("CutIndex") for s in shapes} == settings              # every layer used, every shape on one


def test_notes_last_with_lightburns_attributes(project):
    _, root = project
    notes = root[-1]
    assert notes.tag == "Notes" and list(notes.attrib) == REFERENCE["Notes"]["attributes"]
