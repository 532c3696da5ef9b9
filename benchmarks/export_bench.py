"""Export timings and figures: solve a built-in design once, then build and write the sheets.

    .venv/bin/python benchmarks/export_bench.py [--surface revolution:n=40] [--type B]
                                                [--materials paper300gsm,plywood1.5] [--solved DIR]

The default design is the issue's Fig. 1 size (B on a 40 x 40 grid of a surface of revolution,
8000 faces). ``--solved DIR`` reads a solve output folder instead of solving (``--save DIR``
writes one). Prints the load, then per material: faces, sheets, parts, cut and path length,
estimated job time, unlabelled faces; then the seconds of each phase: layout (geometry, labels,
nesting), each writer (all sheets), the job estimate, the preview PNG, report.html, and
``export_sheets`` as the CLI runs it, with the four laser formats only (``files``) and with the
preview and report too (``all``). A material the design does not suit (features erased by the
kerf or the hinge slots) is reported and skipped. Times are wall-clock: compare rows of one run;
``--cpu`` prints the process's CPU seconds instead (steadier on a machine shared with other jobs).
"""
from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

FORMATS = ("dxf", "svg", "lbrn2", "gcode")
CLOCK = [time.perf_counter]     # time.process_time with --cpu


def timed(fn, *args, **kwargs):
    t = CLOCK[0]()
    out = fn(*args, **kwargs)
    return out, CLOCK[0]() - t


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--surface", default="revolution:n=40")
    ap.add_argument("--type", default="B")
    ap.add_argument("--materials", default="paper300gsm,plywood1.5,cardboard1,steel0.5")
    ap.add_argument("--bed", default=None, help="override bed WxH to force splits")
    ap.add_argument("--solved", default=None, help="read this solve output folder instead of solving")
    ap.add_argument("--save", default=None, help="write the solved design to this folder")
    ap.add_argument("--cpu", action="store_true", help="CPU seconds of the process instead of wall-clock")
    args = ap.parse_args()
    if args.cpu:
        CLOCK[0] = time.process_time
    print(f"load average {' '.join(f'{v:.2f}' for v in os.getloadavg())}")

    from kirigami_fab import parse_surface, solve
    from kirigami_fab.errors import ExportError
    from kirigami_fab.fabrication import load_material
    from kirigami_fab.fabrication.feasibility import check_features
    from kirigami_fab.io.export import export_sheets, job_estimate, render_preview
    from kirigami_fab.fabrication.sheets import build_layout
    from kirigami_fab.io.registry import WRITERS
    from kirigami_fab.io.report_html import render_report_html
    from kirigami_fab.io.solved import read_solved, write_solved

    if args.solved:
        result, t_solve = timed(read_solved, args.solved)
        what = f"{args.solved} (read)"
    else:
        result, t_solve = timed(solve, parse_surface(args.surface), args.type)
        what = f"{args.surface} {args.type}"
        if args.save:
            write_solved(result, args.save, preview=False, report=False)
    print(f"{what}: {result.topology.n_faces} faces, {t_solve:.2f} s, converged={result.converged}")
    print(f"{'material':14s} {'sheets':>6s} {'parts':>5s} {'cut m':>7s} {'path m':>7s} {'job min':>7s} {'unlab':>5s} | "
          f"{'layout':>6s} {'dxf':>5s} {'svg':>5s} {'lbrn2':>5s} {'gcode':>5s} {'job':>5s} {'png':>5s} {'html':>5s} | "
          f"{'files':>6s} {'all':>6s}  (s)")
    for name in args.materials.split(","):
        mat = load_material(name)
        if args.bed:
            w, h = (float(v) for v in args.bed.split("x"))
            mat = mat.with_options(layout={"bed_width": w, "bed_height": h})
        try:
            check_features(result, mat)
        except ExportError as exc:
            print(f"{name:14s} skipped: {exc}")
            continue
        layout, t_layout = timed(build_layout, result, mat)
        writers = {}
        for fmt in FORMATS:
            _, writers[fmt] = timed(lambda f=fmt, sheets=layout.sheets: [WRITERS[f].render(s, reproducible=True)
                                                                         for s in sheets])
        _, t_job = timed(lambda sheets=layout.sheets: [job_estimate(s) for s in sheets])
        with tempfile.TemporaryDirectory() as tmp:
            _, t_png = timed(render_preview, layout, Path(tmp) / "sheets.png")
            manifest, t_files = timed(export_sheets, result, mat, f"{tmp}/files", formats=FORMATS, reproducible=True,
                                      preview=False, report=False)
            _, t_html = timed(render_report_html, result, layout=layout, manifest=manifest)
            m, t_all = timed(export_sheets, result, mat, f"{tmp}/all", formats=FORMATS, reproducible=True)
        unl = sum(len(p.unlabelled) for p in layout.parts)
        print(f"{name:14s} {len(m['sheets']):6d} {len(m['parts']):5d} {m['through_cut_length_mm'] / 1000:7.2f} "
              f"{m['total_cut_length_mm'] / 1000:7.2f} {m['estimated_job_seconds'] / 60:7.1f} {unl:5d} | "
              f"{t_layout:6.2f} " + " ".join(f"{writers[f]:5.2f}" for f in FORMATS) +
              f" {t_job:5.2f} {t_png:5.2f} {t_html:5.2f} | {t_files:6.2f} {t_all:6.2f}")
    print(f"load average {' '.join(f'{v:.2f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
