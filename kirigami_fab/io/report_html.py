"""``report.html``: one self-contained page of a solved (and exported) kirigami.

The page holds M in 3D (three.js, shipped as package data under ``data/report/vendor/three``, MIT) with
orbit and zoom, a fold slider from M-bar (t = 0) to M (t = 1) along :class:`~kirigami_fab.
fold_path.FoldPath`, faces coloured by an error field, the metrics, the faces at fault, the
laser sheets (after an export) and an assembly guide. Nothing is loaded at view time: three.js
and the page script are inlined (three.js through an import map of ``data:`` URLs) and every
array is embedded as base64 little-endian binary.

The fold slider evaluates the same path as the library: each face's motion relative to its
spanning-tree parent is stored as screw parameters (:attr:`FoldPath.screws`) and the page
composes them root first, then averages the moved corners per vertex and adds the end-state
correction, like :meth:`FoldPath.vertices`. Positions and screws are float64, so both end
states are M-bar and M to round-off.
"""
from __future__ import annotations

import base64
import html
import json
import math
from functools import lru_cache
from importlib import resources
from pathlib import Path

import numpy as np
from scipy.sparse.csgraph import breadth_first_order

from ..fabrication.folds import fold_lines
from ..fabrication.labels import face_label_texts
from ..fabrication.operations import CUT_ORDER, hex_colour
from ..fold_path import FoldPath
from ..mesh.polygon_arrays import face_adjacency_graph, face_halfedges
from ..result import KirigamiResult
from ..solver.collision import find_collisions
from ..solver.verify import face_planarity, flipped_faces, overlapping_pairs, surface_distances
from ..tolerances import Tolerances
from .atomic import write_text

#: fields the faces can be coloured by: key -> (label, scale)
FIELDS = {
    "planarity": ("planarity error (diagonal distance / mean edge)", "log"),
    "isometry": ("isometry error (|L-bar - L| / L, worst edge)", "log"),
    "reference": ("distance to the reference / its bbox diagonal", "log"),
    "fold_angle": ("fold angle (largest at the face, degrees)", "linear"),
}
#: faces at fault: key -> what it means
FAULTS = {
    "flipped": "flipped faces of M-bar (clockwise or bow-tie)",
    "overlapping": "faces of M-bar that overlap another",
    "colliding": "faces of M that intersect another",
}
#: report.json keys the page shows (the large per-vertex lists stay in report.json)
REPORT_KEYS = ("type", "converged", "failed", "iterations", "seconds", "metrics", "counts", "parameters")
PROBE_T = 0.5
REPORT_HTML = "report.html"


def _b64(array: np.ndarray, dtype: str) -> str:
    return base64.b64encode(np.ascontiguousarray(array, dtype=np.dtype(dtype).newbyteorder("<")).tobytes()).decode("ascii")


@lru_cache(maxsize=None)
def _asset(name: str) -> str:
    return resources.files("kirigami_fab").joinpath("data", "report", name).read_text(encoding="utf-8")


def _data_url(name: str) -> str:
    return "data:text/javascript;base64," + base64.b64encode(_asset(name).encode("utf-8")).decode("ascii")


# ---- per-face fields and faults ----------------------------------------------------------------
def _mean_edge(result: KirigamiResult) -> float:
    edges = result.topology.edges
    L = np.linalg.norm(result.M[edges[:, 1]] - result.M[edges[:, 0]], axis=1)
    return float(L[L > 0].mean()) if (L > 0).any() else 1.0


def _edge_to_faces_max(topology, edge_values: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
    """(F,) the largest value over the edges of each face (0 where a face has none)."""
    out = np.zeros(topology.n_faces)
    ef = topology.edge_faces
    keep = np.ones(len(ef), dtype=bool) if mask is None else mask
    for side in (0, 1):
        f = ef[:, side]
        ok = keep & (f >= 0)
        np.maximum.at(out, f[ok], edge_values[ok])
    return out


def face_fields(result: KirigamiResult, reference=None) -> dict[str, np.ndarray]:
    """(F,) per-face values of every colour field (see :data:`FIELDS`).

    ``reference`` (vertices, triangles): the surface for the distance field; default: the
    triangulated base mesh ``result.base`` (the input base mesh right after a solve; the
    optimised B when read back from a solved folder).
    """
    topo = result.topology
    mean_edge = _mean_edge(result)
    planarity = result.face_planarity if result.face_planarity is not None else \
        face_planarity(result.M, topo.faces, mean_edge)
    edges = topo.edges
    L = np.linalg.norm(result.M[edges[:, 1]] - result.M[edges[:, 0]], axis=1)
    Lbar = np.linalg.norm(result.Mbar[edges[:, 1]] - result.Mbar[edges[:, 0]], axis=1)
    isometry = _edge_to_faces_max(topo, np.abs(Lbar - L) / np.maximum(L, 1e-12 * mean_edge))
    if reference is None:
        reference = (np.asarray(result.base.vertices), np.asarray(result.base.triangles()))
    ref_vertices = np.asarray(reference[0], dtype=np.float64)
    diagonal = float(np.linalg.norm(ref_vertices.max(axis=0) - ref_vertices.min(axis=0))) or 1.0
    base_points = result.M[topo.base_vertex_class]
    distance = surface_distances(base_points, reference) / diagonal
    base_faces = np.asarray(result.base.faces)
    ref_field = distance[base_faces[topo.face_base]].max(axis=1)
    fold = np.degrees(np.abs(np.asarray(result.fold_angles)))
    fold_field = _edge_to_faces_max(topo, fold, topo.fold_edges)
    return {"planarity": np.asarray(planarity, dtype=np.float64), "isometry": isometry,
            "reference": ref_field, "fold_angle": fold_field}


def faulty_faces(result: KirigamiResult, *, collisions: bool = True) -> dict[str, np.ndarray]:
    """Sorted face indices at fault (see :data:`FAULTS`); a check the metrics report as clean is skipped."""
    m = result.metrics
    faces = result.faces
    out = {name: np.zeros(0, dtype=np.int64) for name in FAULTS}
    if m.flipped_faces:
        zero = Tolerances().zero_area * _mean_edge(result) ** 2
        out["flipped"] = np.flatnonzero(flipped_faces(result.Mbar, faces, zero))
    if m.overlapping_pairs:
        out["overlapping"] = np.unique(overlapping_pairs(result.Mbar, faces))
    if m.colliding_pairs and collisions:
        out["colliding"] = np.unique(find_collisions(result.M, result.topology).face_pairs)
    return out


# ---- assembly guide ----------------------------------------------------------------------------
def _base_face_rings(result: KirigamiResult, start: int) -> np.ndarray:
    """(n_base_faces,) BFS ring of every base face from ``start`` over shared base edges (-1: unreached)."""
    faces = np.asarray(result.base.faces)
    n = len(faces)
    graph = face_adjacency_graph(face_halfedges(faces), np.repeat(np.arange(n), faces.shape[1]), n)
    visit, pred = breadth_first_order(graph, start, directed=False, return_predecessors=True)
    ring = np.full(n, -1, dtype=np.int64)
    ring[start] = 0
    for f in visit[1:]:   # BFS order: a predecessor's ring is known first
        ring[f] = ring[pred[f]] + 1
    return ring


def assembly_guide(result: KirigamiResult, path, layout=None) -> dict:
    """Folding order (boxes first, ring by ring from the fold path's root), part joints, side up.

    Returns {"steps": [{"title", "text"}], "step_of_face": (F,) int, "side_up": str, "joints": [...]}.
    """
    topo = result.topology
    parent, levels = path.spanning_tree
    root_face = int(levels[0][0])
    ring = _base_face_rings(result, int(topo.face_base[root_face]))
    texts, _ = face_label_texts(topo)
    box_number = np.full(topo.n_base_faces, -1, dtype=np.int64)
    box_number[topo.box_faces] = np.arange(len(topo.box_faces)) + 1
    folds = fold_lines(result)
    fold_base = topo.face_base[folds.faces]               # (m, 2) base faces on the two sides
    ring_of_fold = ring[fold_base].max(axis=1)
    inside_box = fold_base[:, 0] == fold_base[:, 1]
    face_ring = ring[topo.face_base]
    vertex_ring = np.full(topo.n_vertices, np.iinfo(np.int64).max)
    np.minimum.at(vertex_ring, topo.faces.ravel(), np.repeat(face_ring, 4))
    pairs = topo.closing_pairs
    pair_ring = vertex_ring[pairs].max(axis=1) if len(pairs) else np.zeros(0, dtype=np.int64)
    steps = []
    unreached = ring < 0
    n_rings = int(ring.max()) + 1 if (~unreached).any() else 0
    for k in range(n_rings):
        bases = np.flatnonzero(ring == k)
        boxes = box_number[bases]
        boxes = np.sort(boxes[boxes > 0])
        here = ring_of_fold == k
        box_folds = here & inside_box
        join_folds = here & ~inside_box
        names = ", ".join(map(str, boxes[:40])) + (" ..." if len(boxes) > 40 else "")
        what = f"box{'es' if len(boxes) != 1 else ''} {names}" if len(boxes) else \
            f"{len(bases)} base face{'s' if len(bases) != 1 else ''}"
        text = (f"Fold {what}: {int((box_folds & folds.mountain).sum())} mountain and "
                f"{int((box_folds & ~folds.mountain).sum())} valley folds inside the boxes")
        if k > 0:
            text += (f"; then join them to ring {k - 1}: {int((join_folds & folds.mountain).sum())} mountain and "
                     f"{int((join_folds & ~folds.mountain).sum())} valley folds between boxes")
        n_pairs = int((pair_ring == k).sum())
        if n_pairs:
            text += f", and close {n_pairs} vertex pair{'s' if n_pairs != 1 else ''} that meet in M (glue or pin them)"
        steps.append({"title": "Start: the box at the middle of the sheet" if k == 0 else f"Ring {k}",
                      "text": text + "."})
    step_of_face = np.where(face_ring >= 0, face_ring, max(n_rings - 1, 0))
    joints = []
    if layout is not None:
        for name, entry in sorted(layout.label_map.items(), key=lambda kv: (kv[0][0], int(kv[0][1:]) if kv[0][1:].isdigit() else 0)):
            if entry.get("kind") == "joint":
                joints.append({"label": name, "parts": sorted(set(entry["parts"])),
                               "faces": [texts[f] for f in entry["faces"] if f >= 0]})
        if joints:
            steps.append({"title": "Join the parts",
                          "text": f"The design is cut in {len(layout.parts)} parts. Join each pair of parts at the fold "
                                  "engraved with the same J label on both sides (list below), folding that joint like "
                                  "the others."})
    side = ("Cut and fold with the engraved side up: it is the +z side of M-bar, the side the boxes stand out "
            "of. A mountain fold (magenta) bends the sheet away from you (it closes toward the bottom), a valley "
            "fold (cyan) toward you.")
    if layout is not None and layout.info.get("membrane_side"):
        side += f" The membrane of the hinges goes on the {layout.info['membrane_side']} side."
    return {"steps": steps, "step_of_face": step_of_face.astype(np.int64), "side_up": side, "joints": joints,
            "labels": texts}


# ---- sheets -------------------------------------------------------------------------------------
def _path_d(items, height: float) -> str:
    parts = []
    for it in items:
        p = np.round(np.column_stack([it.points[:, 0], height - it.points[:, 1]]), 2)
        coords = " ".join(f"{x:g},{y:g}" for x, y in p)
        parts.append(f"M{coords}{'Z' if it.closed else ''}")
    return "".join(parts)


def _faces_d(P: np.ndarray, faces: np.ndarray, transform: np.ndarray, height: float) -> str:
    q = P[faces] @ transform[:, :2].T + transform[:, 2]
    return "".join("M" + " ".join(f"{x:.2f},{height - y:.2f}" for x, y in poly) + "Z" for poly in q)


def sheets_section(result: KirigamiResult, layout, manifest: dict, faults: dict[str, np.ndarray],
                   step_of_face: np.ndarray | None = None) -> dict:
    """Inline SVG of every sheet and its tables.

    The SVG is in mm with true proportions, one group per layer, faults overlaid, and the faces of
    each assembly step as a hidden path the page shows when the step is picked.
    """
    faulty = np.unique(np.concatenate([f for f in faults.values()])) if faults else np.zeros(0, dtype=np.int64)
    part_of_face = {}
    for k, part in enumerate(layout.parts):
        for f in part.faces:
            part_of_face[int(f)] = k
    svgs = []
    P = np.asarray(result.Mbar)
    for sheet in layout.sheets:
        W, H = sheet.width, sheet.height
        groups = [f'<rect class="bed" x="0" y="0" width="{W:g}" height="{H:g}"/>']
        for op in CUT_ORDER:
            items = sheet.by_op(op)
            if not items:
                continue
            layer = op.style.layer
            groups.append(f'<path class="layer layer-{layer}" data-layer="{layer}" stroke="{hex_colour(op)}" '
                          f'd="{_path_d(items, H)}"/>')
        on_sheet = [k for k, pl in enumerate(layout.placements) if pl.sheet == sheet.index]
        if step_of_face is not None:
            for step in np.unique(step_of_face):
                d = "".join(_faces_d(P, result.faces[np.asarray(layout.parts[k].faces)[
                    step_of_face[layout.parts[k].faces] == step]], np.asarray(layout.placements[k].transform), H)
                    for k in on_sheet)
                if d:
                    groups.insert(1, f'<path class="step" data-step="{int(step)}" d="{d}"/>')
        polys = []
        for k in on_sheet:
            mine = [f for f in faulty if part_of_face.get(int(f)) == k]
            if mine:
                polys.append(_faces_d(P, result.faces[mine], np.asarray(layout.placements[k].transform), H))
        if polys:
            groups.append(f'<path class="layer layer-FAULTS" data-layer="FAULTS" d="{"".join(polys)}"/>')
        svgs.append({"index": sheet.index, "width": W, "height": H, "parts": sheet.part_names,
                     "svg": (f'<svg class="sheet" viewBox="0 0 {W:g} {H:g}" data-sheet="{sheet.index}" '
                             f'xmlns="http://www.w3.org/2000/svg">{"".join(groups)}</svg>')})
    bill = []
    for part, placement, entry in zip(layout.parts, layout.placements, manifest["parts"], strict=True):
        lo, hi = np.min(P[result.faces[part.faces]].reshape(-1, 2), axis=0), np.max(P[result.faces[part.faces]].reshape(-1, 2), axis=0)
        kinds = np.asarray(result.topology.face_kind)[part.faces]
        bill.append({"name": part.name, "sheet": placement.sheet, "faces": int(len(part.faces)),
                     "tops": int((kinds == 0).sum()), "sides": int((kinds == 1).sum()), "flat": int((kinds == 2).sum()),
                     "size_mm": [round(float(v), 1) for v in hi - lo], "rotated": bool(placement.rotated),
                     "joints": entry["joints"]})
    return {"sheets": svgs, "bill": bill, "material": manifest["material"], "hinges": manifest.get("hinges", {}),
            "per_sheet": [{k: s[k] for k in ("index", "files", "lengths_mm", "through_cut_mm", "seconds")}
                          for s in manifest["sheets"]],
            "cut_length_by_layer_mm": manifest["cut_length_by_layer_mm"],
            "through_cut_length_mm": manifest["through_cut_length_mm"],
            "total_cut_length_mm": manifest["total_cut_length_mm"],
            "estimated_job_seconds": manifest["estimated_job_seconds"]}


# ---- the page -----------------------------------------------------------------------------------
def _field_label(name: str, result: KirigamiResult, reference) -> str:
    if name != "reference" or reference is not None:
        return FIELDS[name][0]
    source = str(getattr(result.base, "source", "") or "")
    name = Path(source).name if source and not source.startswith("<") else "as given to the solver"
    return f"distance to the base mesh ({name}) / its bbox diagonal"


def _probe_vertices(n: int) -> list[int]:
    return sorted({0, n // 3, n // 2, (2 * n) // 3, n - 1})


def report_data(result: KirigamiResult, *, layout=None, manifest: dict | None = None, reference=None,
                title: str | None = None) -> dict:
    """Everything the page shows, as JSON-ready data (arrays base64)."""
    from .solved import report_dict       # io.solved imports this module

    topo = result.topology
    path = FoldPath.from_result(result)
    parent, levels = path.spanning_tree
    rotvec, centre, advance = path.screws
    full = report_dict(result)
    report = {k: full[k] for k in REPORT_KEYS}
    fields = face_fields(result, reference)
    faults = faulty_faces(result)
    guide = assembly_guide(result, path, layout)
    folds = fold_lines(result)
    edges = topo.edges[folds.edge]
    cut = topo.edges[topo.cut_edges]
    data = {
        "format": 1,
        "title": title or f"{result.kind} kirigami, {topo.n_faces} faces",
        "report": report,
        "mesh": {"n_vertices": int(topo.n_vertices), "n_faces": int(topo.n_faces),
                 "flat": _b64(result.Mbar, "f8"), "folded": _b64(result.M, "f8"), "faces": _b64(topo.faces, "u4"),
                 "kind": _b64(topo.face_kind, "u1"), "kinds": ["top", "side", "flat"]},
        "fold": {"parent": _b64(parent, "i4"), "order": _b64(np.concatenate(levels), "u4"),
                 "rotvec": _b64(rotvec, "f8"), "centre": _b64(centre, "f8"), "advance": _b64(advance, "f8"),
                 "probe_t": PROBE_T, "probe_vertices": _probe_vertices(topo.n_vertices)},
        "edges": {"mountain": _b64(edges[folds.mountain], "u4"), "valley": _b64(edges[~folds.mountain], "u4"),
                  "cut": _b64(cut, "u4")},
        "fields": {name: {"label": _field_label(name, result, reference), "scale": FIELDS[name][1],
                          "values": _b64(values, "f4"), "min": float(values.min()), "max": float(values.max())}
                   for name, values in fields.items()},
        "faults": {name: {"label": FAULTS[name], "faces": [int(f) for f in faces]} for name, faces in faults.items()},
        "assembly": {"steps": guide["steps"], "step_of_face": _b64(guide["step_of_face"], "u2"),
                     "side_up": guide["side_up"], "joints": guide["joints"]},
        "sheets": None if layout is None else sheets_section(result, layout, manifest, faults,
                                                             guide["step_of_face"]),
    }
    return data


def _without_nan(data):
    """``data`` with every NaN or infinite float as None: JSON has no such numbers, the page shows null as "-"."""
    if isinstance(data, float):
        return data if math.isfinite(data) else None
    if isinstance(data, dict):
        return {key: _without_nan(value) for key, value in data.items()}
    if isinstance(data, (list, tuple)):
        return [_without_nan(value) for value in data]
    return data


def _json_for_script(data) -> str:
    # inside <script>: no "</" may appear (it could close the element)
    return json.dumps(_without_nan(data), separators=(",", ":"), allow_nan=False).replace("</", "<\\/")


def render_report_html(result: KirigamiResult, *, layout=None, manifest: dict | None = None, reference=None,
                       title: str | None = None) -> str:
    """The page as one string (see module docstring)."""
    data = report_data(result, layout=layout, manifest=manifest, reference=reference, title=title)
    sheets_html = ""
    if data["sheets"] is not None:
        sheets_html = "".join(f'<figure class="sheet-figure"><figcaption>sheet {s["index"]}: {s["width"]:g} x {s["height"]:g} mm'
                              f' ({html.escape(", ".join(s["parts"]))})</figcaption>{s["svg"]}</figure>'
                              for s in data["sheets"]["sheets"])
        for s in data["sheets"]["sheets"]:
            del s["svg"]
    import_map = json.dumps({"imports": {"three": _data_url("vendor/three/three.module.min.js"),
                                         "three/addons/OrbitControls.js": _data_url("vendor/three/OrbitControls.js")}})
    page = _asset("report_template.html")
    replacements = {
        "{{TITLE}}": html.escape(data["title"]),
        "{{IMPORT_MAP}}": import_map,
        "{{DATA}}": _json_for_script(data),
        "{{SHEETS}}": sheets_html,
        "{{APP}}": _asset("report_app.js"),
        "{{THREE_LICENSE}}": html.escape(_asset("vendor/three/LICENSE")),
    }
    for key, value in replacements.items():
        page = page.replace(key, value)
    return page


def write_report_html(path, result: KirigamiResult, *, layout=None, manifest: dict | None = None, reference=None,
                      title: str | None = None) -> Path:
    """Write ``report.html`` atomically; returns its path."""
    path = Path(path)
    write_text(path, render_report_html(result, layout=layout, manifest=manifest, reference=reference, title=title))
    return path


def read_report_data(page: str) -> dict:
    """The embedded data of a page written by :func:`render_report_html` (for tests and tools)."""
    start_tag = '<script type="application/json" id="report-data">'
    start = page.index(start_tag) + len(start_tag)
    end = page.index("</script>", start)
    return json.loads(page[start:end].replace("<\\/", "</"))


def decode_array(text: str, dtype: str, width: int | None = None) -> np.ndarray:
    """An embedded base64 array (little-endian ``dtype``), reshaped to (-1, width) when given."""
    a = np.frombuffer(base64.b64decode(text), dtype=np.dtype(dtype).newbyteorder("<"))
    return a.reshape(-1, width) if width else a
