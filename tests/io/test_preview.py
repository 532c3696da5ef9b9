"""The sheets preview (``sheets.png``): deterministic bytes, panel sizes, operation colours."""
from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from kirigami_fab.fabrication import load_material
from kirigami_fab.fabrication.operations import OPERATIONS, Operation
from kirigami_fab.fabrication.sheets import build_layout
from kirigami_fab.io.export import PREVIEW_EDGE, PREVIEW_SHEET, render_preview
from kirigami_fab.testing import flat_box_kirigami

DPI = 110
PANEL_H = round(4.6 * DPI)
HEADER = round(0.5 * DPI)


def _layout(material: str, bed: tuple[float, float] | None = None):
    mat = load_material(material)
    if bed is not None:
        mat = mat.with_options(layout={"bed_width": bed[0], "bed_height": bed[1]})
    return build_layout(flat_box_kirigami(3, 2, kind="B"), mat)


@pytest.fixture(scope="module", params=["paper300gsm", "plywood1.5"])
def layout(request):
    return _layout(request.param)


def test_preview_is_byte_stable(layout, tmp_path):
    render_preview(layout, tmp_path / "a.png", dpi=DPI)
    render_preview(layout, tmp_path / "b.png", dpi=DPI)
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()


def test_preview_size_and_colours(layout, tmp_path):
    render_preview(layout, tmp_path / "p.png", dpi=DPI)
    img = Image.open(tmp_path / "p.png")
    assert img.mode == "RGB"
    sheet = layout.sheets[0]
    assert img.size == (round(PANEL_H * max(sheet.width / sheet.height, 0.6)), HEADER + PANEL_H)
    panel = np.asarray(img)[HEADER:]                      # below the title and the legend
    colours = {tuple(c) for c in panel.reshape(-1, 3).tolist()}
    assert PREVIEW_SHEET in colours and PREVIEW_EDGE in colours
    drawn = [op for op in (Operation.CUT_OUTER, Operation.CUT_INNER, Operation.FOLD_MOUNTAIN, Operation.FOLD_VALLEY,
                           Operation.HINGE_SLOT) if sheet.by_op(op)]
    assert Operation.CUT_OUTER in drawn
    for op in drawn:
        assert OPERATIONS[op].rgb in colours, op
    absent = [op for op in OPERATIONS if not sheet.by_op(op) and op not in (Operation.ENGRAVE, Operation.REFERENCE)]
    for op in absent:                                    # only the legend shows an operation the sheet lacks
        assert OPERATIONS[op].rgb not in colours, op


def test_preview_panels_per_sheet(tmp_path):
    layout = _layout("paper300gsm", bed=(60.0, 60.0))
    n = len(layout.sheets)
    assert n >= 2
    render_preview(layout, tmp_path / "p.png", dpi=DPI)
    cols, rows = min(n, 3), -(-n // 3)
    w, h = layout.sheets[0].width, layout.sheets[0].height
    assert Image.open(tmp_path / "p.png").size == (cols * round(PANEL_H * max(w / h, 0.6)), HEADER + rows * PANEL_H)
