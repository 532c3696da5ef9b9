"""One colour per operation in every format: DXF, SVG and .lbrn2 agree with LightBurn's palette."""
from __future__ import annotations

import io
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from kirigami_fab.fabrication.operations import (CUT_ORDER, LIGHTBURN_PALETTE, LIGHTBURN_TOOL_LAYERS, OPERATIONS,
                                                 Operation, colour_table_markdown, nearest_aci)
from kirigami_fab.fabrication.sheets import build_layout
from kirigami_fab.io.registry import WRITERS
from kirigami_fab.testing import flat_box_kirigami

SVG_NS = "{http://www.w3.org/2000/svg}"
DOC = Path(__file__).resolve().parents[2] / "docs" / "fabrication-colours.md"


@pytest.fixture(scope="module", params=["paper300gsm", "plywood1.5"])
def sheet(request):
    return build_layout(flat_box_kirigami(2, 2, kind="B"), request.param).sheets[0]


def _rgb_of_int(value: int) -> tuple[int, int, int]:
    return (value >> 16) & 255, (value >> 8) & 255, value & 255


def _dxf_colours(sheet):
    """layer name -> (layer true colour, layer ACI, {entity true colours}, {entity ACIs}) as ezdxf reads them."""
    import ezdxf
    doc = ezdxf.read(io.StringIO(WRITERS["dxf"].render(sheet, reproducible=True).decode()))
    out = {}
    for layer in doc.layers:
        if layer.dxf.name in ("0", "Defpoints"):
            continue
        ents = [e for e in doc.modelspace() if e.dxf.layer == layer.dxf.name]
        out[layer.dxf.name] = (_rgb_of_int(layer.dxf.true_color), layer.dxf.color,
                               {_rgb_of_int(e.dxf.true_color) for e in ents}, {e.dxf.color for e in ents})
    return out


def _svg_colours(sheet):
    """operation layer name -> set of stroke colours of its groups."""
    root = ET.fromstring(WRITERS["svg"].render(sheet, reproducible=True))
    out = {}
    for g in root.iter(f"{SVG_NS}g"):
        if g.get("stroke"):
            layer = g.get("id").split("-", 1)[1]
            out.setdefault(layer, set()).add(tuple(int(g.get("stroke")[i:i + 2], 16) for i in (1, 3, 5)))
    return out


def _lbrn2_indices(sheet):
    """CutIndex of the shapes, per position in the file, and the CutSetting indices."""
    root = ET.fromstring(WRITERS["lbrn2"].render(sheet, reproducible=True))
    settings = {int(cs.find("index").get("Value")): cs for cs in root.findall("CutSetting")}
    return [int(s.get("CutIndex")) for s in root.findall("Shape")], settings


def test_every_format_draws_each_operation_in_its_lightburn_palette_colour(sheet):
    dxf, svg = _dxf_colours(sheet), _svg_colours(sheet)
    shape_indices, settings = _lbrn2_indices(sheet)
    # the lbrn2 shapes are written in cutting order: map them back to the sheet's operations
    order = {op: i for i, op in enumerate(CUT_ORDER)}
    ops_in_file_order = [it.op for it in sorted(sheet.items, key=lambda it: order[it.op])]
    assert len(shape_indices) == len(ops_in_file_order)
    for op in CUT_ORDER:
        if not sheet.by_op(op):
            continue
        style = OPERATIONS[op]
        palette = LIGHTBURN_PALETTE[style.lightburn_index]
        layer_tc, layer_aci, ent_tc, ent_aci = dxf[style.layer]
        assert layer_tc == palette and ent_tc == {palette}, op
        assert layer_aci == nearest_aci(palette) and ent_aci == {layer_aci}, op
        assert svg[style.layer] == {palette}, op
        lbrn = {i for i, o in zip(shape_indices, ops_in_file_order, strict=False) if o is op}
        assert lbrn == {style.lightburn_index}, op
        assert style.lightburn_index in settings


def test_dxf_r12_carries_the_nearest_colour_index(sheet):
    import ezdxf
    doc = ezdxf.read(io.StringIO(WRITERS["dxf-r12"].render(sheet, reproducible=True).decode()))
    for op in CUT_ORDER:
        style = OPERATIONS[op]
        assert doc.layers.get(style.layer).dxf.color == nearest_aci(style.rgb)


def test_colours_indices_and_aci_are_distinct_per_operation():
    styles = list(OPERATIONS.values())
    assert len({s.lightburn_index for s in styles}) == len(styles)
    assert len({s.rgb for s in styles}) == len(styles)
    assert len({s.aci for s in styles}) == len(styles)      # R12 readers can tell them apart too
    assert 7 not in {s.aci for s in styles}                 # ACI 7 is black or white by background


def test_reference_bar_is_on_a_tool_layer_named_as_such_and_output_layers_are_not():
    ref = OPERATIONS[Operation.REFERENCE]
    assert ref.lightburn_index in LIGHTBURN_TOOL_LAYERS and ref.lightburn_name == "T1"
    assert "T1" in ref.layer and "NO_OUTPUT" in ref.layer and not Operation.REFERENCE.output
    for op in CUT_ORDER:
        if op.output:
            assert OPERATIONS[op].lightburn_index not in LIGHTBURN_TOOL_LAYERS


def test_reference_layer_is_not_plotted_in_dxf(sheet):
    import ezdxf
    doc = ezdxf.read(io.StringIO(WRITERS["dxf"].render(sheet, reproducible=True).decode()))
    assert doc.layers.get(OPERATIONS[Operation.REFERENCE].layer).dxf.plot == 0
    assert all(doc.layers.get(OPERATIONS[op].layer).dxf.plot == 1 for op in CUT_ORDER if op.output)


def test_nearest_aci_finds_exact_matches():
    assert nearest_aci((255, 0, 0)) == 1 and nearest_aci((0, 0, 255)) == 5 and nearest_aci((255, 0, 255)) == 6


def test_documented_table_is_the_generated_one():
    text = DOC.read_text(encoding="utf-8")
    assert colour_table_markdown() in text, "docs/fabrication-colours.md is out of date: regenerate its table"
    assert re.search(r"\| `CUT_OUTER` \| C02 \(index 2\) \| `#FF0000`", text)
