"""``export_sheets``: solved kirigami -> laser files, manifest and preview, written all-or-nothing.

Every file of the set is first written into a staging folder beside the output folder; only
when all of them exist is the staging folder swapped with the output folder in one step
(:mod:`kirigami_fab.io.output_set`). Any failure or kill leaves the output folder as it was.
The set is written here, above fabrication: the sheets, checks and estimates come from there.
"""
from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np

from ..errors import ExportError
from ..fabrication.feasibility import check_features
from ..fabrication.folds import fold_lines
from ..fabrication.labels import text_box, text_strokes
from ..fabrication.materials import Material, load_material
from ..fabrication.operations import CUT_ORDER, OPERATIONS, OUTPUT_ORDER, THROUGH_CUTS, Operation
from ..fabrication.sheets import build_layout
from ..fabrication.toolpath import polyline_lengths, sheet_times, toolpaths
from .gcode import grbl_requirements
from .output_set import OutputSet, SetKind
from .registry import DEFAULT_FORMATS, EXTRA_FORMATS, WRITERS
from .report_html import REPORT_HTML, render_report_html
from .step import write_step

MANIFEST = "manifest.json"
PREVIEW = "sheets.png"


def parse_formats(formats) -> tuple[str, ...]:
    if isinstance(formats, str):
        formats = [f for f in formats.split(",")]
    out = []
    for f in formats:
        f = f.strip().lower()
        if not f:
            continue
        if f not in WRITERS and f not in EXTRA_FORMATS:
            raise ExportError(f"unknown format {f!r} (choose from {', '.join([*WRITERS, *EXTRA_FORMATS])})")
        if f not in out:
            out.append(f)
    if not out:
        raise ExportError("no output format given")
    return tuple(out)


def job_estimate(sheet) -> dict:
    """Cut length per operation (mm, as drawn in the files) and laser time (s) of the G-code.

    The time is that of the tool path (:mod:`kirigami_fab.fabrication.toolpath`): ``seconds`` with
    acceleration (trapezoidal moves, the preset's acceleration and junction deviation),
    ``seconds_lower_bound`` at constant speed. ``toolpath_lengths_mm`` is what the laser runs
    (kerf-offset in software kerf mode).
    """
    lengths, tool_lengths = {}, {}
    for op in OUTPUT_ORDER:
        items = sheet.by_op(op)
        if items:
            lengths[op.style.layer] = round(sum(polyline_lengths([it.points for it in items],
                                                                 [it.closed for it in items])), 3)
    paths = toolpaths(sheet)
    for p, length in zip(paths, polyline_lengths(p.points for p in paths), strict=True):
        key = p.op.style.layer
        tool_lengths[key] = tool_lengths.get(key, 0.0) + length * p.passes
    travel_mm = 0.0
    pos = np.zeros(2)
    for p in paths:
        for _ in range(p.passes):
            travel_mm += float(np.linalg.norm(p.points[0] - pos))
            pos = p.points[-1]
    travel_mm += float(np.linalg.norm(pos))
    through = sum(v for k, v in lengths.items() if Operation(k) in THROUGH_CUTS)
    seconds, lower_bound = sheet_times(sheet)
    return {"lengths_mm": lengths, "through_cut_mm": round(through, 3),
            "toolpath_lengths_mm": {k: round(v, 3) for k, v in tool_lengths.items()},
            "travel_mm": round(travel_mm, 3),
            "seconds": round(seconds, 1), "seconds_lower_bound": round(lower_bound, 1),
            "grbl_settings": grbl_requirements(sheet, paths)}


PREVIEW_BACKGROUND = (255, 255, 255)
PREVIEW_SHEET = (0xf6, 0xef, 0xe2)
PREVIEW_EDGE = (0x99, 0x99, 0x99)
PREVIEW_TEXT = (0x22, 0x22, 0x22)
_PREVIEW_SUPERSAMPLE = 2          # drawn at twice the size, then box-reduced: smooth lines
_LEGEND = (  # (operation, what the legend calls it), in the legend's order
    (Operation.CUT_OUTER, "outer"), (Operation.CUT_INNER, "inner"), (Operation.FOLD_MOUNTAIN, "mountain"),
    (Operation.FOLD_VALLEY, "valley"), (Operation.HINGE_SLOT, "hinge"), (Operation.ENGRAVE, "engrave"),
    (Operation.REFERENCE, "reference"))


def _draw_text(draw, text: str, x: float, y: float, cap: float, fill, width: int, max_w: float | None = None) -> float:
    """Hershey ``text`` with its ink box's top-left at (x, y) px, cap height ``cap`` px; returns its width.

    The same single-stroke font as the engraved labels: no font file, the same pixels everywhere.
    Text wider than ``max_w`` is shrunk to fit, down to 70 %, then cut with "...".
    """
    strokes, w, h = text_strokes(text)
    if max_w is not None and w * cap > max_w:
        if w * cap * 0.7 <= max_w:
            cap = max_w / w
        else:
            cap *= 0.7
            keep = len(text)
            while keep > 1 and text_box(text[:keep] + "...")[0] * cap > max_w:
                keep -= 1
            text = text[:keep] + "..."
            strokes, w, h = text_strokes(text)
    cx, cy = x + w * cap / 2, y + h * cap / 2
    for st in strokes:
        pts = np.column_stack([cx + st[:, 0] * cap, cy - st[:, 1] * cap]).tolist()
        if len(pts) >= 2:
            draw.line([tuple(p) for p in pts], fill=fill, width=width, joint="curve")
    return w * cap


def render_preview(layout, path: Path, dpi: int = 110) -> None:
    """``sheets.png``: every sheet with its paths in their operations' colours, titles and a legend.

    Drawn with Pillow (matplotlib's import alone took longer than the drawing); deterministic:
    the same layout gives the same bytes. One panel per sheet, up to 3 per row, 4.6 in high at ``dpi``.
    """
    from PIL import Image, ImageDraw

    k = _PREVIEW_SUPERSAMPLE
    n = len(layout.sheets)
    cols = min(n, 3)
    rows = math.ceil(n / cols)
    W, H = layout.sheets[0].width, layout.sheets[0].height
    panel_h = round(4.6 * dpi)
    panel_w = round(panel_h * max(W / H, 0.6))
    header, title, margin = round(0.5 * dpi), round(0.2 * dpi), round(0.08 * dpi)
    img_w, img_h = cols * panel_w, header + rows * panel_h
    img = Image.new("RGB", (img_w * k, img_h * k), PREVIEW_BACKGROUND)
    draw = ImageDraw.Draw(img)
    cap = 0.075 * dpi * k                       # about 8 pt text
    pad = margin * k
    _draw_text(draw, f"{layout.material.name}: {n} sheet(s) {W:g} x {H:g} mm", pad, pad, cap, PREVIEW_TEXT, k,
               max_w=img_w * k - 2 * pad)
    x, y = pad, pad + 2.2 * cap
    for op, name in _LEGEND:
        style = OPERATIONS[op]
        label = f"{name} {style.lightburn_name}"
        need = 3 * cap + text_box(label)[0] * cap + 1.5 * cap
        if x + need > img_w * k - pad and x > pad:
            x, y = pad, y + 1.8 * cap
        draw.line([(x, y + cap / 2), (x + 2.4 * cap, y + cap / 2)], fill=style.rgb, width=2 * k)
        x += 3 * cap + _draw_text(draw, label, x + 3 * cap, y, cap, PREVIEW_TEXT, k) + 1.5 * cap
    for i, sheet in enumerate(layout.sheets):
        left, top = (i % cols) * panel_w * k, (header + (i // cols) * panel_h) * k
        _draw_text(draw, f"sheet {sheet.index}: {', '.join(sheet.part_names)}", left + pad, top + pad, cap,
                   PREVIEW_TEXT, k, max_w=panel_w * k - 2 * pad)
        box_top = top + (title + margin) * k
        avail_w, avail_h = (panel_w - 2 * margin) * k, (panel_h - title - 2 * margin) * k
        scale = min(avail_w / W, avail_h / H)
        ox = left + pad + (avail_w - W * scale) / 2
        oy = box_top + (avail_h - H * scale) / 2 + H * scale     # y of the sheet's y = 0 (y up in mm)
        draw.rectangle([ox, oy - H * scale, ox + W * scale, oy], fill=PREVIEW_SHEET, outline=PREVIEW_EDGE, width=k)
        for op in CUT_ORDER:
            items = sheet.by_op(op)
            if not items:
                continue
            lw = max(1, k // 2) if op in (Operation.ENGRAVE, Operation.REFERENCE) else k   # 0.5 and 1 px
            rgb = OPERATIONS[op].rgb
            for it in items:
                p = it.points
                xy = np.column_stack([ox + p[:, 0] * scale, oy - p[:, 1] * scale])
                if it.closed:
                    xy = np.vstack([xy, xy[:1]])
                if len(xy) >= 2:
                    draw.line(xy.ravel().tolist(), fill=rgb, width=lw)
    img = img.reduce(k)
    img.save(path, format="PNG", optimize=False)


def _export_files(folder: Path) -> set:
    """Names of the export set in ``folder`` (its manifest's file list)."""
    try:
        files = json.loads((folder / MANIFEST).read_text(encoding="utf-8")).get("files", [])
    except (OSError, ValueError, AttributeError):
        return set()
    return {name for name in files if isinstance(name, str) and "/" not in name}


EXPORT_SET = SetKind(marker=MANIFEST, files=_export_files)


def export_output(out_dir, inputs=()) -> OutputSet:
    """The :class:`OutputSet` of an export folder (open it before solving, see export_sheets)."""
    return OutputSet(out_dir, EXPORT_SET, inputs=inputs)


def export_sheets(result, material, out_dir, formats=DEFAULT_FORMATS, reproducible: bool = False,
                  progress=None, *, preview: bool = True, step_options: dict | None = None, report: bool = True) -> dict:
    """Write ``out_dir/sheet-NN.<ext>`` for every format, ``manifest.json`` and ``sheets.png``.

    ``material`` is a :class:`Material` or a preset name / path. Returns the manifest dict.
    ``progress(stage: str, fraction: float)`` is called as work proceeds. Formats: see
    :data:`kirigami_fab.io.registry.WRITERS`; ``"step"`` calls :func:`kirigami_fab.io.step.write_step`
    (OpenCascade is imported only for its ``occ`` writer). ``report``: also ``report.html`` (:mod:`kirigami_fab.io.report_html`)
    with these sheets. Raises ExportError / MaterialError; on error nothing is written.
    ``out_dir`` is a folder path or an open :class:`OutputSet` (then the caller closes it).
    """
    material = material if isinstance(material, Material) else load_material(material)
    formats = parse_formats(formats)
    if "dxf-r12" in formats:   # once per export, not per sheet
        warnings.warn("DXF R12 has no units variable ($INSUNITS): the .r12.dxf files are in millimetres "
                      "(their first line says so); check the unit on import", stacklevel=2)
    output = out_dir if isinstance(out_dir, OutputSet) else export_output(out_dir)
    owned = not output.is_open
    output.open()
    try:
        check_features(result, material)
        layout = build_layout(result, material, progress=progress)
        stage = output.path
        names: list[str] = []
        sheets_info = []
        for sheet in layout.sheets:
            files = []
            for fmt in formats:
                if fmt not in WRITERS:
                    continue
                writer = WRITERS[fmt]
                name = f"sheet-{sheet.index:02d}.{writer.extension}"
                (stage / name).write_bytes(writer.render(sheet, reproducible=reproducible))
                files.append(name)
            names += files
            est = job_estimate(sheet)
            sheets_info.append({"index": sheet.index, "files": files, "parts": sheet.part_names, **est})
            if progress:
                progress(f"sheet {sheet.index}/{len(layout.sheets)} written", 0.8 + 0.15 * sheet.index / len(layout.sheets))
        step_entry = None
        if "step" in formats:
            step_entry = write_step(result, material, stage, reproducible=reproducible, progress=progress,
                                    **(step_options or {}))
            names += sorted(str(Path(p).name) for p in step_entry["files"].values())
        manifest = make_manifest(result, layout, sheets_info, formats, reproducible)
        if step_entry is not None:
            manifest["step"] = step_entry
        if preview:
            render_preview(layout, stage / PREVIEW)
            names.append(PREVIEW)
        if report:
            (stage / REPORT_HTML).write_text(render_report_html(result, layout=layout, manifest=manifest),
                                             encoding="utf-8", newline="\n")
            names.append(REPORT_HTML)
        names.append(MANIFEST)
        manifest["files"] = sorted(names)
        (stage / MANIFEST).write_text(json.dumps(manifest, indent=1, sort_keys=False) + "\n", encoding="utf-8")
        output.commit()
    except OSError as exc:
        if isinstance(exc, ExportError):
            raise
        raise ExportError(f"{output.out}: cannot write ({exc.strerror or exc})") from None
    finally:
        if owned:
            output.close()
    if progress:
        progress("done", 1.0)
    return manifest


def make_manifest(result, layout, sheets_info, formats, reproducible) -> dict:
    m = layout.material
    parts = []
    for part, pl in zip(layout.parts, layout.placements, strict=True):
        parts.append({"name": part.name, "sheet": pl.sheet, "faces": [int(f) for f in part.faces],
                      "transform": [[round(float(v), 6) for v in row] for row in pl.transform],
                      "rotated": pl.rotated, "joints": [f"J{j}" for j in part.joints],
                      "unlabelled_faces": list(part.unlabelled)})
    total_len = {}
    for s in sheets_info:
        for k, v in s["lengths_mm"].items():
            total_len[k] = round(total_len.get(k, 0.0) + v, 3)
    manifest = {
        "generator": "kirigami_fab export",
        "formats": list(formats),
        "material": {"name": m.name, "description": m.description, "thickness_mm": m.thickness, "kerf_mm": m.kerf,
                     "kerf_compensation": m.kerf_compensation, "fold_method": m.fold.method,
                     "source": Path(m.source).name if m.source else "",
                     "bed_mm": [m.layout.bed_width, m.layout.bed_height]},
        "design": {"type": result.kind, "faces": int(result.topology.n_faces), "converged": bool(result.converged),
                   "parameters": {k: v for k, v in result.parameters.items() if isinstance(v, (int, float, str, bool))}},
        "hinges": layout.info,
        "sheets": sheets_info,
        "parts": parts,
        "labels": layout.label_map,
        "total_cut_length_mm": round(sum(total_len.values()), 3),
        "cut_length_by_layer_mm": total_len,
        "through_cut_length_mm": round(sum(s["through_cut_mm"] for s in sheets_info), 3),
        "estimated_job_seconds": round(sum(s["seconds"] for s in sheets_info), 1),
        "estimated_job_seconds_lower_bound": round(sum(s["seconds_lower_bound"] for s in sheets_info), 1),
        "time_estimate": {"model": "GRBL planner: trapezoidal moves with acceleration, corner speeds by junction "
                                   "deviation, at rest at every start and end of a cut or travel; the lower bound "
                                   "runs every move at full speed",
                          "acceleration_mm_s2": m.acceleration, "junction_deviation_mm": m.junction_deviation,
                          "travel_speed_mm_s": m.travel_speed},
    }
    if m.fold.method == "bend":
        f = fold_lines(result)
        r, t, k = m.fold.inner_radius, m.thickness, m.fold.k_factor
        ba = (r + k * t) * f.rho
        bd = 2 * (r + t) * np.tan(f.rho / 2) - ba
        manifest["bends"] = {"k_factor": k, "inner_radius_mm": r,
                             "bend_allowance_mm": [round(float(ba.min()), 4), round(float(ba.max()), 4)] if len(f) else [],
                             "bend_deduction_mm": [round(float(bd.min()), 4), round(float(bd.max()), 4)] if len(f) else [],
                             "applied": False}
    return manifest
