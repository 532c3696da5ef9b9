"""Parts and sheets: the fabrication geometry of a solved kirigami, ready for the writers.

Pipeline (:func:`build_layout`): choose the hinge side, split M-bar into parts that fit the
bed, build each part's geometry in M-bar coordinates (cut loops with kerf, folds, hinge slots,
perforations, labels, glue tabs), nest the parts, and place them on sheets with a 100 mm
reference bar. A :class:`Sheet` is a flat list of :class:`SheetItem` polylines in millimetres
(origin bottom-left, y up), grouped by part and ordered for cutting, which every writer consumes.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import Polygon

from .._arrays import frozen_array
from ..mesh.polygon_arrays import kept_halfedges
from . import folds as _folds
from .hinges import choose_membrane_side, hinge_gap, slot_polygons
from .kerf import dilate, swallowed_edges
from .labels import Label, face_label_texts, fit_heights, text_size, text_strokes
from .layout import nest, rect_of, split_to_fit
from .loops import material_polygon, polygon_rings
from .materials import Material, load_material
from .operations import Operation
from .perforation import perforate

REFERENCE_STRIP = 12.0   # mm reserved at the bottom of every sheet for the reference bar


@dataclass(frozen=True, eq=False)
class SheetItem:
    part: str                 # group name ("P01", "reference")
    op: Operation
    points: np.ndarray        # (k, 2) mm, sheet coordinates
    closed: bool

    def __post_init__(self):
        object.__setattr__(self, "points", frozen_array(self.points, dtype=np.float64))

    @property
    def length(self) -> float:
        p = np.vstack([self.points, self.points[:1]]) if self.closed else self.points
        return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


@dataclass(frozen=True, eq=False)
class Part:
    """One piece of the sheet in M-bar coordinates (before placement)."""

    name: str
    faces: np.ndarray
    paths: tuple                # ((Operation, (k,2) array, closed), ...)
    labels: tuple               # Label, ...
    footprint: object           # shapely convex hull of everything the laser touches
    joints: tuple = ()          # joint ids on this part
    unlabelled: tuple = ()      # faces that got no label (no room)


@dataclass(frozen=True, eq=False)
class Placement:
    part: int
    sheet: int
    transform: np.ndarray       # (2, 3) affine M-bar -> sheet
    rotated: bool


@dataclass(frozen=True, eq=False)
class Sheet:
    index: int                  # 1-based
    width: float
    height: float
    items: tuple                # SheetItem, in cutting order
    material: Material
    title: str = ""

    def by_op(self, op: Operation) -> list[SheetItem]:
        return [it for it in self.items if it.op is op]

    @property
    def part_names(self) -> list[str]:
        return list(dict.fromkeys(it.part for it in self.items if it.part != "reference"))


@dataclass(frozen=True, eq=False)
class Layout:
    sheets: tuple
    parts: tuple
    placements: tuple
    material: Material
    label_map: dict             # label text -> {face, kind, part}
    info: dict = field(default_factory=dict)


# ---- per-edge lookups ----------------------------------------------------------------------
def _edge_index(topology, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Topology edge index of vertex pairs (a, b) (-1 if not an edge)."""
    n = topology.n_vertices
    keys = topology.edges[:, 0] * n + topology.edges[:, 1]
    q = np.minimum(a, b) * n + np.maximum(a, b)
    i = np.searchsorted(keys, q)
    i = np.clip(i, 0, len(keys) - 1)
    return np.where(keys[i] == q, i, -1)


def _face_edges(topology) -> np.ndarray:
    """(F, 4) topology edge index of each face edge i -> i+1 (-1 for collapsed edges)."""
    f = topology.faces
    return _edge_index(topology, f, np.roll(f, -1, axis=1)).reshape(f.shape)


# ---- the design-wide decisions ---------------------------------------------------------------
def hinge_plan(result, material: Material) -> dict:
    """Membrane side and per-edge gap (mm) for membrane hinges; empty plan otherwise."""
    if material.fold.method != "membrane":
        return {"side": None, "gap": np.zeros(len(result.topology.edges))}
    folds = _folds.fold_lines(result)
    fs = material.fold
    side = choose_membrane_side(folds, material.thickness, fs.membrane_thickness, fs.hinge_model, fs.membrane_side)
    gap = np.zeros(len(result.topology.edges))
    gap[folds.edge] = hinge_gap(folds.rho, material.thickness, fs.membrane_thickness, folds.closes_toward == side, fs.hinge_model)
    return {"side": side, "gap": gap}


def _tab_polygon(p0, p1, other_face_poly, height):
    """Glue tab on the segment p0->p1 extending into ``other_face_poly`` (clipped to it)."""
    d = p1 - p0
    L = float(np.hypot(*d))
    if L < 1e-9:
        return None
    u = d / L
    h = min(height, 0.4 * L)
    inset = h / math.tan(math.radians(60))
    normal = np.array([-u[1], u[0]])
    for sign in (1.0, -1.0):
        n = sign * normal
        quad = Polygon([p0, p1, p1 + n * h - u * inset, p0 + n * h + u * inset])
        clipped = quad.intersection(other_face_poly)
        if clipped.area > 0.5 * quad.area:
            return clipped if isinstance(clipped, Polygon) else None
    return None


def build_part(result, material: Material, faces: np.ndarray, name: str, plan: dict, joint_id: dict,
               texts: list[str], hole_texts: dict, tab_edges: dict) -> Part:
    """Geometry of one part (see module docstring).

    ``joint_id``: topology edge -> joint number; ``tab_edges``: topology edge -> (owner face)
    for glue tabs owned by this part.
    """
    topo = result.topology
    P = np.asarray(result.Mbar)
    kerf = material.geometric_kerf
    mask = np.zeros(topo.n_faces, dtype=bool)
    mask[faces] = True
    paths: list = []

    # glue tabs owned by this part (they reach into the neighbouring part's face)
    tabs, tab_segments = [], []
    for e, (_owner, other) in sorted(tab_edges.items()):
        a, b = topo.edges[e]
        poly = _tab_polygon(P[a], P[b], shapely.polygons(P[topo.faces[other]]), material.layout.tab_height)
        if poly is not None:
            tabs.append(poly)
            tab_segments.append(P[[a, b]])
    region = material_polygon(P, topo.faces, faces, extra=tabs)

    folds = _folds.fold_lines(result, mask)
    method = material.fold.method
    gap = plan["gap"]
    if method == "membrane":
        g = gap[folds.edge]
        wide = g > material.kerf
        if wide.any():
            slots = shapely.union_all(slot_polygons(folds.segments[wide], g[wide]))
            region = region.difference(slots)
        else:
            slots = None
        lines = shapely.linestrings(folds.segments[~wide]) if (~wide).any() else []
        for line in lines:
            piece = line.difference(slots) if slots is not None else line
            for geom in getattr(piece, "geoms", [piece]):
                if not geom.is_empty and geom.length > 1e-6:
                    paths.append((Operation.HINGE_SLOT, np.asarray(geom.coords), False))
    else:
        segments = folds.segments
        mountain = folds.mountain
        if tab_segments:
            segments = np.concatenate([segments, np.asarray(tab_segments)])
            mountain = np.concatenate([mountain, np.zeros(len(tab_segments), dtype=bool)])  # tabs fold under: valley
        if method in ("perforate", "bend"):
            fs = material.fold
            perf = perforate(segments, fs.cut, fs.bridge, fs.end_bridge, kerf, material.min_feature)
            seg_mountain = mountain[perf.fold]
            for seg, m in zip(perf.segments, seg_mountain, strict=True):
                paths.append((Operation.FOLD_MOUNTAIN if m else Operation.FOLD_VALLEY, seg, False))
        else:  # score: the whole fold line, at score power
            for seg, m in zip(segments, mountain, strict=True):
                paths.append((Operation.FOLD_MOUNTAIN if m else Operation.FOLD_VALLEY, seg, False))

    # cut loops, kerf-compensated; slits narrower than the kerf become single-line cuts
    cut_region = dilate(region, kerf)
    outer, inner = polygon_rings(cut_region)
    paths.extend((Operation.CUT_OUTER, r, True) for r in outer)
    paths.extend((Operation.CUT_INNER, r, True) for r in inner)
    he, _ = kept_halfedges(topo.faces, faces)
    n = topo.n_vertices
    keys = he[:, 0] * n + he[:, 1]
    boundary = he[~np.isin(keys, he[:, 1] * n + he[:, 0])]
    if kerf > 0 and len(boundary):
        seg = P[boundary]
        lost = swallowed_edges(seg, cut_region, kerf)
        paths.extend((Operation.HINGE_SLOT, s, False) for s in seg[lost])

    labels, unlabelled = _part_labels(result, material, faces, mask, plan, joint_id, texts, hole_texts)
    footprint = _footprint(cut_region, [p for op, p, closed in paths if not closed], max(kerf, 1e-3) / 2)
    joints = tuple(sorted(joint_id[e] for e in joint_id if mask[topo.edge_faces[e]].any()))
    return Part(name=name, faces=np.sort(faces), paths=tuple(paths), labels=tuple(labels), footprint=footprint,
                joints=joints, unlabelled=tuple(unlabelled))


def _footprint(cut_region, open_paths: list, radius: float):
    """Convex hull of the cut region and of the open paths buffered by ``radius`` (what the laser touches).

    Nesting needs only the convex hull: that of the pieces is that of their union, without the
    overlay. A path farther than 2 ``radius`` inside the region's own hull cannot add a point to it,
    so only the others are buffered (most fold lines lie inside).
    """
    if open_paths:
        counts = [len(p) for p in open_paths]
        lines = shapely.linestrings(np.concatenate(open_paths), indices=np.repeat(np.arange(len(counts)), counts))
    else:
        lines = np.array([], dtype=object)
    hull = shapely.convex_hull(cut_region)
    if len(lines) and isinstance(hull, shapely.Polygon) and not hull.is_empty:
        shapely.prepare(hull)
        inside = shapely.contains_properly(hull, lines) & ~shapely.dwithin(hull.exterior, lines, 2.0 * radius)
        lines = lines[~inside]
    touched = shapely.buffer(lines, radius)
    return shapely.convex_hull(shapely.geometrycollections([cut_region, *touched]))


def _part_labels(result, material, faces, mask, plan, joint_id, texts, hole_texts):
    topo = result.topology
    P = np.asarray(result.Mbar)
    lab = material.labels
    kerf = material.geometric_kerf
    base_cl = kerf / 2 + lab.clearance
    fe = _face_edges(topo)[faces]                     # (m, 4)
    quads = P[topo.faces[faces]]                      # (m, 4, 2)
    extra = np.where(fe >= 0, plan["gap"][np.maximum(fe, 0)] / 2, 0.0)
    labels, unlabelled = [], []

    # split-edge labels "J<k>": beside the edge, inside this part's face
    joint_h = min(lab.height_max, 1.4 * lab.height_min)
    is_joint = np.zeros(len(topo.edges), dtype=bool)
    if joint_id:
        is_joint[list(joint_id)] = True
    jf, jk = np.nonzero((fe >= 0) & is_joint[np.maximum(fe, 0)])
    if len(jf):
        a = quads[jf, jk]
        b = quads[jf, (jk + 1) % 4]
        d = b - a
        u = d / np.linalg.norm(d, axis=1, keepdims=True)
        inward = np.stack([-u[:, 1], u[:, 0]], axis=1)   # faces are CCW: interior on the left
        jt = [f"J{joint_id[int(e)]}" for e in fe[jf, jk]]
        w, h = text_size(jt, lab.font)
        centre = (a + b) / 2 + inward * (base_cl + extra[jf, jk] + joint_h / 2)[:, None]
        cl = np.full((len(jf), 4), base_cl) + extra[jf]
        cl[np.arange(len(jf)), jk] = 0.0     # the centre already sits inside that edge's clearance
        s = fit_heights(quads[jf], cl, centre, u, w, h)
        for i in range(len(jf)):
            hh = min(joint_h, s[i])
            if hh >= lab.height_min * 0.99:
                labels.append(Label(jt[i], int(faces[jf[i]]), tuple(centre[i]), tuple(u[i]), float(hh)))
        extra[jf, jk] += joint_h + lab.clearance

    # face labels (with the label of an adjacent hole appended)
    ftexts = [texts[f] + (" " + hole_texts[f] if f in hole_texts else "") for f in faces]
    w, h = text_size(ftexts, lab.font)
    e = np.roll(quads, -1, axis=1) - quads
    longest = np.argmax(np.linalg.norm(e, axis=2), axis=1)
    u = e[np.arange(len(faces)), longest]
    norm = np.linalg.norm(u, axis=1, keepdims=True)
    # a collapsed face (pyramid top) has no edge to write along; it gets no label (fits nothing)
    u = np.where(norm > 0, u / np.where(norm > 0, norm, 1.0), np.array([1.0, 0.0]))
    cl = base_cl + extra
    mean = quads.mean(axis=1)
    v = np.stack([-u[:, 1], u[:, 0]], axis=1)
    across = np.einsum("mkj,mj->mk", quads - mean[:, None], v)      # extent of the face across the text
    candidates = [mean, np.asarray(shapely.get_coordinates(shapely.centroid(shapely.polygons(quads))))]
    for t in (-0.3, -0.15, 0.15, 0.3):   # slide across the text toward the wider side of a trapezoid
        candidates.append(mean + v * (t * (across.max(axis=1) - across.min(axis=1)))[:, None])
    scores = np.stack([fit_heights(quads, cl, c, u, w, h) for c in candidates])
    best = np.argmax(scores, axis=0)
    s = scores[best, np.arange(len(faces))]
    centre = np.stack(candidates)[best, np.arange(len(faces))]
    height = np.minimum(s, lab.height_max)
    for i, f in enumerate(faces):
        if height[i] >= lab.height_min:
            labels.append(Label(ftexts[i], int(f), tuple(centre[i]), tuple(u[i]), float(height[i])))
        else:
            unlabelled.append(int(f))
    return labels, unlabelled


def _hole_texts(result) -> tuple[dict, dict]:
    """Hole label "H<k>" attached to the largest face touching each hole: face -> text, text -> hole."""
    topo = result.topology
    P = np.asarray(result.Mbar)
    areas = shapely.area(shapely.polygons(P[topo.faces]))
    out, holes = {}, {}
    touching_faces = _faces_touching(topo, topo.holes)
    for k, _loop in enumerate(topo.holes):
        touching = touching_faces[k]
        if not len(touching):
            continue
        order = touching[np.argsort(-areas[touching], kind="stable")]
        face = next((int(f) for f in order if int(f) not in out), int(order[0]))
        text = f"H{k + 1}"
        out[face] = (out[face] + " " + text) if face in out else text
        holes[text] = {"hole": k, "base_vertex": int(topo.hole_base_vertex[k]), "face": face}
    return out, holes


def _faces_touching(topology, loops) -> list[np.ndarray]:
    """For each vertex loop, the sorted ids of the faces with a corner on it."""
    from scipy.sparse import csr_matrix

    if not len(loops):
        return []
    lengths = np.array([len(loop) for loop in loops])
    loop_vertex = csr_matrix((np.ones(lengths.sum()), (np.repeat(np.arange(len(loops)), lengths),
                                                       np.concatenate([np.asarray(loop, dtype=np.int64) for loop in loops]))),
                             shape=(len(loops), topology.n_vertices))
    f = topology.faces
    vertex_face = csr_matrix((np.ones(f.size), (f.ravel(), np.repeat(np.arange(len(f)), f.shape[1]))),
                             shape=(topology.n_vertices, len(f)))
    touching = (loop_vertex @ vertex_face).tocsr()
    touching.sort_indices()
    return [touching.indices[touching.indptr[k]:touching.indptr[k + 1]].astype(np.int64) for k in range(len(loops))]


# ---- placing parts on sheets ------------------------------------------------------------------
def _order_paths(items: list[SheetItem], band: float = 25.0) -> list[SheetItem]:
    """Cutting order: by operation, then serpentine bands over the sheet (short travel, deterministic).

    Consecutive items of one label (same part, op and first-stroke key) stay together.
    """
    def key(it):
        x, y = it.points[0]
        row = int(y // band)
        return (it.op.style.order, row, x if row % 2 == 0 else -x)
    return sorted(items, key=key)


def build_layout(result, material: Material, progress=None) -> Layout:
    """Split, build, nest and place: the sheets to cut (see module docstring)."""
    material = load_material(material)
    topo = result.topology
    lay = material.layout
    W = lay.bed_width - 2 * lay.margin
    H = lay.bed_height - 2 * lay.margin - REFERENCE_STRIP
    kerf = material.geometric_kerf
    plan = hinge_plan(result, material)
    texts, _ = face_label_texts(topo)
    hole_texts, hole_map = _hole_texts(result)
    P = np.asarray(result.Mbar)
    tabs_on = lay.glue_tabs and material.fold.method != "membrane"
    pad = kerf / 2 + (lay.tab_height if tabs_on else 0.0)

    def footprint(fids):
        return shapely.buffer(material_polygon(P, topo.faces, fids), pad + 1e-6) if pad > 0 else material_polygon(P, topo.faces, fids)

    if progress:
        progress("splitting", 0.05)
    groups = split_to_fit(result, W - lay.spacing, H - lay.spacing, footprint)
    part_of_face = np.full(topo.n_faces, -1, dtype=np.int64)
    for k, g in enumerate(groups):
        part_of_face[g] = k
    joints = _folds.joint_edges(result, part_of_face)
    joint_id = {int(e): k + 1 for k, e in enumerate(joints)}
    tab_owner = {}
    if tabs_on:
        ef = topo.edge_faces
        for e in joints:
            f0, f1 = int(ef[e, 0]), int(ef[e, 1])
            owner, other = (f0, f1) if part_of_face[f0] < part_of_face[f1] else (f1, f0)
            tab_owner.setdefault(int(part_of_face[owner]), {})[int(e)] = (owner, other)
    parts = []
    for k, g in enumerate(groups):
        if progress:
            progress(f"part {k + 1}/{len(groups)}", 0.1 + 0.6 * k / max(len(groups), 1))
        parts.append(build_part(result, material, g, f"P{k + 1:02d}", plan, joint_id, texts, hole_texts,
                                tab_owner.get(k, {})))
    # nest the parts' rotated rectangles
    rects = [rect_of(p.footprint) for p in parts]
    sizes = np.array([[w + lay.spacing, h + lay.spacing] for _, w, h in rects]).reshape(-1, 2)
    if progress:
        progress("nesting", 0.75)
    placed = nest(sizes, W, H)
    n_sheets = 1 + max(p[0] for p in placed)
    sheet_items: list[list[SheetItem]] = [[] for _ in range(n_sheets)]
    placements = []
    for k, (part, (angle, _w, _h), (b, x, y, rot)) in enumerate(zip(parts, rects, placed, strict=True)):
        c, s = math.cos(-angle), math.sin(-angle)
        R = np.array([[c, -s], [s, c]])
        if rot:
            R = np.array([[0.0, -1.0], [1.0, 0.0]]) @ R
        coords = shapely.get_coordinates(part.footprint) @ R.T
        lo = coords.min(axis=0)
        t = np.array([lay.margin + x + lay.spacing / 2, lay.margin + REFERENCE_STRIP + y + lay.spacing / 2]) - lo
        A = np.column_stack([R, t])
        placements.append(Placement(part=k, sheet=b + 1, transform=frozen_array(A), rotated=bool(rot)))
        items = sheet_items[b]
        for op, pts, closed in part.paths:
            items.append(SheetItem(part.name, op, pts @ R.T + t, closed))
        for label in part.labels:
            for stroke in label.strokes(material.labels.font, A):
                items.append(SheetItem(part.name, Operation.ENGRAVE, stroke, False))
    sheets = []
    for i, items in enumerate(sheet_items):
        items = _order_paths(items) + _reference_items(material)
        sheets.append(Sheet(index=i + 1, width=lay.bed_width, height=lay.bed_height, items=tuple(items),
                            material=material, title=f"kirigami_fab sheet {i + 1} of {n_sheets}, {material.name}"))
    label_map = {}
    kinds = topo.face_kind_names
    for _k, part in enumerate(parts):
        for label in part.labels:
            for token in label.text.split(" "):
                if token.startswith("J"):
                    label_map.setdefault(token, {"kind": "joint", "faces": [], "parts": []})
                    label_map[token]["faces"].append(label.face)
                    label_map[token]["parts"].append(part.name)
                elif token.startswith("H"):
                    label_map[token] = {"kind": "hole", **hole_map[token], "part": part.name}
                else:
                    label_map[token] = {"kind": kinds[label.face], "face": label.face, "part": part.name,
                                        "base_face": int(topo.face_base[label.face])}
    info = {"membrane_side": plan["side"], "max_hinge_gap": float(plan["gap"].max()) if len(plan["gap"]) else 0.0,
            "joints": len(joint_id), "glue_tabs": bool(tabs_on)}
    return Layout(sheets=tuple(sheets), parts=tuple(parts), placements=tuple(placements), material=material,
                  label_map=label_map, info=info)


def _reference_items(material: Material) -> list[SheetItem]:
    """100 mm bar with 10 mm ticks at the sheet's bottom-left, material and kerf written beside it."""
    m = material.layout.margin
    usable = material.layout.bed_width - 2 * m
    bar_len = 100.0 if usable >= 100.0 else 50.0
    x0, y0 = m, m + 2.0
    bar = np.array([[x0, y0 + 3], [x0, y0], [x0 + bar_len, y0], [x0 + bar_len, y0 + 3]])
    items = [SheetItem("reference", Operation.REFERENCE, bar, False)]
    for k in range(1, int(bar_len // 10)):
        items.append(SheetItem("reference", Operation.REFERENCE,
                               np.array([[x0 + 10 * k, y0], [x0 + 10 * k, y0 + (2.0 if k == 5 else 1.2)]]), False))
    mode = "geometry" if material.kerf_compensation == "geometry" else "laser software"
    text = f"{bar_len:g} mm  {material.name}  t {material.thickness:g} mm  kerf {material.kerf:g} mm ({mode})"
    strokes, w, h = text_strokes(text, material.labels.font)
    room = usable - bar_len - 4.0
    if room >= 2.5 * w:        # beside the bar
        size = 2.5
        origin = np.array([x0 + bar_len + 4.0 + size * w / 2, y0 + size * h / 2])
    else:                      # above it, as large as fits
        size = min(2.5, usable / w)
        origin = np.array([x0 + size * w / 2, y0 + 4.5 + size * h / 2])
    for s in strokes:
        items.append(SheetItem("reference", Operation.REFERENCE, origin + size * s, False))
    return items
