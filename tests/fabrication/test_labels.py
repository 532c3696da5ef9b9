"""Label strokes put together per character equal the font package's own rendering."""
from __future__ import annotations

import numpy as np
import pytest

from kirigami_fab.fabrication.labels import BASE_LINE, CAP_LINE, _font, available_fonts, text_size, text_strokes

TEXTS = ["12.3", "F17 H2", "J45", "", " ", "abc XYZ 0123456789 .-", "100 mm  paper300gsm  t 0.3 mm  kerf 0.1 mm (geometry)",
         "\u00e9?"]


def strokes_from_font_package(text: str, font: str):
    """The reference: HersheyFonts.strokes_for_text, scaled to cap height 1 and centred."""
    strokes = [np.asarray(s, dtype=np.float64) for s in _font(font).strokes_for_text(text) if len(s) >= 2]
    if not strokes:
        return (), 0.0, 0.0
    scale = 1.0 / (BASE_LINE - CAP_LINE)
    strokes = [np.column_stack([s[:, 0], -s[:, 1]]) * scale for s in strokes]
    allp = np.concatenate(strokes)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    return tuple(s - (lo + hi) / 2 for s in strokes), float(hi[0] - lo[0]), float(hi[1] - lo[1])


@pytest.mark.parametrize("font", available_fonts())
def test_text_strokes_bit_identical_to_the_font_package(font):
    for text in TEXTS:
        strokes, w, h = text_strokes(text, font)
        ref, ref_w, ref_h = strokes_from_font_package(text, font)
        assert (w, h) == (ref_w, ref_h), text
        assert len(strokes) == len(ref), text
        for a, b in zip(strokes, ref, strict=True):
            assert a.shape == b.shape and a.tobytes() == b.tobytes(), text    # bit for bit, signed zeros too
            assert not a.flags.writeable


def test_text_size_is_the_ink_box():
    w, h = text_size(["12.3", ""], "futural")
    strokes = np.concatenate(text_strokes("12.3", "futural")[0])
    assert w[0] == strokes[:, 0].max() - strokes[:, 0].min() and h[0] == strokes[:, 1].max() - strokes[:, 1].min()
    assert w[1] == 0.0 and h[1] > 0


@pytest.mark.parametrize("font", available_fonts())
def test_text_box_is_the_box_of_the_strokes(font):
    from kirigami_fab.fabrication.labels import text_box

    for text in TEXTS + ["-1", "10.12 H3", "WWW iii"]:
        assert text_box(text, font) == text_strokes(text, font)[1:], text
