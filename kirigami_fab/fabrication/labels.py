"""Engraved labels in a single-line Hershey font, fitted inside faces, never crossing a cut.

Font: the ``hershey-fonts`` package (MIT, 32 Hershey fonts as stroke data in the wheel), so the
label geometry is polylines the laser follows once: no font needs to be installed on the
machine that runs the laser software, and nothing is filled.

Fitting: a label is a text box of aspect ``w : h`` (ink extent at cap height 1) centred at ``c``
along direction ``u`` (the face's longest edge). For a convex face with inward half-planes
``n_i . x <= d_i`` shrunk by a clearance per edge (kerf/2 + label clearance + half the hinge
slot on that edge + room for a split label), the largest cap height is::

    s = min_i (d_i - n_i . c) / (|n_i . u| w / 2 + |n_i . v| h / 2)

computed for all faces at once and clipped to the preset's [height_min, height_max]; a face where
even height_min does not fit gets no label (reported in the manifest).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from HersheyFonts import HersheyFonts

CAP_LINE, BASE_LINE = -12.0, 9.0   # Hershey font units (y down)


@lru_cache(maxsize=None)
def available_fonts() -> tuple[str, ...]:
    return tuple(HersheyFonts().default_font_names)


@lru_cache(maxsize=None)
def _font(name: str):
    font = HersheyFonts()
    font.load_default_font(name)
    return font


@lru_cache(maxsize=None)
def _glyph_strokes(font: str, char: str) -> tuple[np.ndarray, tuple[int, ...], float]:
    """One character's strokes of two or more points: their points, stroke lengths and advance.

    Points are (x, -y), x relative to the character's left side, the render options applied. The
    same arithmetic as ``HersheyFonts.strokes_for_text``, so a text put together from its
    characters has bit-identical points.
    """
    f = _font(font)
    opts = f.render_options
    glyph = next(iter(f.glyphs_for_text(char)), None)
    if glyph is None:
        return np.zeros((0, 2)), (), 0
    points, lengths = [], []
    for stroke in glyph.strokes:
        if len(stroke) >= 2:
            p = np.asarray(stroke).reshape(-1, 2)
            xy = np.column_stack([(p[:, 0] - glyph.left_offset) * opts.scalex,
                                  opts.yofs + p[:, 1] * opts.scaley]).astype(np.float64)
            xy[:, 1] = -xy[:, 1]      # negated as a float, as the reference does (0 -> -0.0)
            points.append(xy)
            lengths.append(len(p))
    advance = opts.spacing + opts.scalex * glyph.char_width
    return (np.concatenate(points) if points else np.zeros((0, 2))), tuple(lengths), advance


@lru_cache(maxsize=65536)
def text_strokes(text: str, font: str = "futural") -> tuple[tuple[np.ndarray, ...], float, float]:
    """Strokes of ``text`` at cap height 1, ink box centred on the origin; returns (strokes, w, h)."""
    pieces, lengths = [], []
    xofs = _font(font).render_options.xofs
    for char in text:
        points, n, advance = _glyph_strokes(font, char)
        if n:
            pieces.append(points + (xofs, -0.0))    # adding -0.0 leaves every y as it is
            lengths += n
        xofs += advance
    if not lengths:
        return (), 0.0, 0.0
    allp = np.concatenate(pieces) * (1.0 / (BASE_LINE - CAP_LINE))
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    allp -= (lo + hi) / 2
    allp.flags.writeable = False
    out, end = [], 0
    for k in lengths:
        out.append(allp[end:end + k])
        end += k
    return tuple(out), float(hi[0] - lo[0]), float(hi[1] - lo[1])


@lru_cache(maxsize=None)
def _glyph_box(font: str, char: str) -> tuple[float, float, float, float] | None:
    """(xmin, xmax, ymin, ymax) of one character's stroke points (as in _glyph_strokes), or None."""
    points, n, _ = _glyph_strokes(font, char)
    if not n:
        return None
    lo, hi = points.min(axis=0).tolist(), points.max(axis=0).tolist()
    return lo[0], hi[0], lo[1], hi[1]


@lru_cache(maxsize=65536)
def text_box(text: str, font: str = "futural") -> tuple[float, float]:
    """(w, h) of text_strokes(text, font), without building the strokes.

    Scaling and shifting are monotone in floating point, so the extremes of the scaled points are
    the scaled extremes: the same numbers as text_strokes returns.
    """
    xofs = _font(font).render_options.xofs
    xmin = xmax = ymin = ymax = None
    for char in text:
        box = _glyph_box(font, char)
        if box is not None:
            x0, x1 = xofs + box[0], xofs + box[1]
            xmin = x0 if xmin is None else min(xmin, x0)
            xmax = x1 if xmax is None else max(xmax, x1)
            ymin = box[2] if ymin is None else min(ymin, box[2])
            ymax = box[3] if ymax is None else max(ymax, box[3])
        xofs += _glyph_strokes(font, char)[2]
    if xmin is None:
        return 0.0, 0.0
    scale = 1.0 / (BASE_LINE - CAP_LINE)
    return float(xmax * scale - xmin * scale), float(ymax * scale - ymin * scale)


def text_size(texts, font: str) -> tuple[np.ndarray, np.ndarray]:
    """(w, h) arrays of the ink box of each text at cap height 1."""
    sizes = np.array([text_box(t, font) for t in texts], dtype=np.float64).reshape(-1, 2)
    return sizes[:, 0], np.maximum(sizes[:, 1], 1e-9)


@dataclass(frozen=True)
class Label:
    text: str
    face: int             # M-bar face it is engraved on (-1: none, e.g. the reference text)
    centre: tuple[float, float]
    direction: tuple[float, float]   # unit reading direction (sign is fixed at placement)
    height: float         # cap height (mm)

    def strokes(self, font: str, transform=None) -> list[np.ndarray]:
        """Polylines in sheet coordinates (``transform``: 2x3 affine applied to centre and u)."""
        c = np.asarray(self.centre)
        u = np.asarray(self.direction)
        if transform is not None:
            A = np.asarray(transform)[:, :2]
            c = A @ c + np.asarray(transform)[:, 2]
            u = A @ u
        if u[0] < -1e-9 or (abs(u[0]) <= 1e-9 and u[1] < 0):
            u = -u     # read left to right on the sheet
        v = np.array([-u[1], u[0]])
        strokes, _, _ = text_strokes(self.text, font)
        return [c + self.height * (s[:, :1] * u + s[:, 1:] * v) for s in strokes]


def fit_heights(quads: np.ndarray, clearance: np.ndarray, centres: np.ndarray, u: np.ndarray,
                w: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Largest cap height per face so the text box fits (see module docstring).

    quads (m, 4, 2) counter-clockwise faces; clearance (m, 4) per edge (edge i runs i -> i+1);
    centres (m, 2); u (m, 2) unit directions; w, h (m,) text box at cap height 1.
    """
    a = quads
    b = np.roll(quads, -1, axis=1)
    e = b - a
    length = np.linalg.norm(e, axis=2)
    valid = length > 1e-12
    n = np.stack([e[..., 1], -e[..., 0]], axis=2) / np.where(valid, length, 1.0)[..., None]   # outward for CCW
    d = np.einsum("mkj,mkj->mk", n, a) - clearance
    v = np.stack([-u[:, 1], u[:, 0]], axis=1)
    room = d - np.einsum("mkj,mj->mk", n, centres)
    need = np.abs(np.einsum("mkj,mj->mk", n, u)) * (w / 2)[:, None] + np.abs(np.einsum("mkj,mj->mk", n, v)) * (h / 2)[:, None]
    s = np.where(valid, room / np.maximum(need, 1e-12), np.inf)
    return s.min(axis=1)


def face_label_texts(topology) -> tuple[list[str], dict]:
    """Label text of every M face (box number for tops, box.side for sides, F<n> for flat faces)."""
    kinds = topology.face_kind
    box_number = np.full(topology.n_base_faces, -1, dtype=np.int64)
    box_number[topology.box_faces] = np.arange(len(topology.box_faces)) + 1
    texts = [""] * topology.n_faces
    side_counter: dict[int, int] = {}
    flat_counter = 0
    for f in range(topology.n_faces):   # small (one string per face), not a geometry hot path
        base = int(topology.face_base[f])
        if kinds[f] == 0:
            texts[f] = f"{box_number[base]}"
        elif kinds[f] == 1:
            k = side_counter.get(base, 0) + 1
            side_counter[base] = k
            texts[f] = f"{box_number[base]}.{k}"
        else:
            flat_counter += 1
            texts[f] = f"F{flat_counter}"
    return texts, {}
