"""DXF headers: real extents, the sheet as limits, units stated (R12 once, in a comment)."""
from __future__ import annotations

import io
import logging
import warnings

import numpy as np
import pytest

from kirigami_fab.fabrication.materials import load_material
from kirigami_fab.fabrication.sheets import build_layout
from kirigami_fab.io.dxf import R12_UNITS_COMMENT
from kirigami_fab.io.registry import WRITERS
from kirigami_fab.testing import flat_box_kirigami


@pytest.fixture(scope="module", params=["paper300gsm", "plywood1.5"])
def sheet(request):
    return build_layout(flat_box_kirigami(2, 2, kind="B"), request.param).sheets[0]


@pytest.mark.parametrize("fmt", ["dxf", "dxf-r12"])
def test_header_extents_are_the_drawing_and_limits_the_sheet(sheet, fmt):
    import ezdxf
    doc = ezdxf.read(io.StringIO(WRITERS[fmt].render(sheet, reproducible=True).decode()))
    pts = np.vstack([it.points for it in sheet.items])
    assert doc.header["$EXTMIN"][:2] == pytest.approx(pts.min(axis=0), abs=1e-6)
    assert doc.header["$EXTMAX"][:2] == pytest.approx(pts.max(axis=0), abs=1e-6)
    assert doc.header["$LIMMIN"] == pytest.approx((0.0, 0.0))
    assert doc.header["$LIMMAX"] == pytest.approx((sheet.width, sheet.height))
    # the drawing lies inside the sheet, so a viewer zooming to the limits shows all of it
    assert (pts.min(axis=0) >= 0).all() and (pts.max(axis=0) <= [sheet.width, sheet.height]).all()


def test_r2010_states_millimetres_in_the_header(sheet):
    import ezdxf
    doc = ezdxf.read(io.StringIO(WRITERS["dxf"].render(sheet, reproducible=True).decode()))
    assert doc.header["$INSUNITS"] == 4 and doc.header["$MEASUREMENT"] == 1


def test_r12_states_its_units_once_and_renders_silently(sheet, caplog):
    with caplog.at_level(logging.WARNING, logger="ezdxf"), warnings.catch_warnings():
        warnings.simplefilter("error")
        text = WRITERS["dxf-r12"].render(sheet, reproducible=True).decode()
    assert not caplog.records
    assert text.startswith(f"999\n{R12_UNITS_COMMENT}\n  0\nSECTION\n")
    assert text.count("millimetres") == 1 and "$INSUNITS\n 70" not in text


def test_r12_warning_once_per_export_not_per_sheet(tmp_path):
    from kirigami_fab.io.export import export_sheets
    material = load_material("paper300gsm").with_options(layout={"bed_width": 150.0, "bed_height": 120.0})
    result = flat_box_kirigami(4, 4, kind="B")
    assert len(build_layout(result, material).sheets) >= 2
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        manifest = export_sheets(result, material, tmp_path / "out", formats="dxf-r12", reproducible=True,
                                 preview=False)
    r12 = [w for w in caught if "R12" in str(w.message)]
    assert len(manifest["sheets"]) >= 2 and len(r12) == 1
    assert str(r12[0].message).count("millimetres") == 1


def _dxf_through_ezdxf_entities(sheet) -> bytes:
    """The reference: every polyline added as an ezdxf LWPOLYLINE entity (the writer's former path)."""
    from collections import OrderedDict

    import ezdxf
    from ezdxf import units

    from kirigami_fab.fabrication.operations import CUT_ORDER, OPERATIONS
    from kirigami_fab.io.dxf import _fixed_metadata, drawing_extents

    with _fixed_metadata(True):
        doc = ezdxf.new("R2010", setup=False, units=units.MM)
        msp = doc.modelspace()
        lo, hi = drawing_extents(sheet)
        msp.reset_extents((lo[0], lo[1], 0.0), (hi[0], hi[1], 0.0))
        msp.reset_limits((0.0, 0.0), (float(sheet.width), float(sheet.height)))
        for op in CUT_ORDER:
            style = OPERATIONS[op]
            layer = doc.layers.add(style.layer, color=style.aci)
            layer.dxf.true_color = style.true_color
            if not op.output:
                layer.dxf.plot = 0
        for item in sheet.items:
            style = item.op.style
            msp.add_lwpolyline([(round(float(x), 6), round(float(y), 6)) for x, y in item.points], format="xy",
                               close=item.closed,
                               dxfattribs={"layer": style.layer, "color": style.aci, "true_color": style.true_color})
        doc.classes.add_required_classes(doc.dxfversion)
        doc.update_all()
        doc.classes.classes = OrderedDict(sorted(doc.classes.classes.items()))
        stream = io.StringIO()
        doc.write(stream)
    return stream.getvalue().encode("utf-8")


@pytest.mark.parametrize("material", ["paper300gsm", "plywood1.5", "cardboard1"])
def test_polylines_written_as_text_equal_ezdxf_entities(material):
    result = flat_box_kirigami(3, 3, kind="B")
    for sheet in build_layout(result, load_material(material)).sheets:
        assert WRITERS["dxf"].render(sheet, reproducible=True) == _dxf_through_ezdxf_entities(sheet)
