"""Export timings and figures: solve a built-in design once, then build and write the sheets.

    .venv/bin/python benchmarks/export_bench.py [--surface enneper:n=20,size=400] [--type B]

Prints, per material: faces, sheets, parts, through-cut and total path length, estimated job
time, unlabelled faces, and the seconds spent in layout (geometry + labels + nesting) and in
writing all four formats.
"""
from __future__ import annotations

import argparse
import tempfile
import time


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--surface", default="enneper:n=20,size=400")
    ap.add_argument("--type", default="B")
    ap.add_argument("--materials", default="plywood1.5,paper300gsm,cardboard1,steel0.5")
    ap.add_argument("--bed", default=None, help="override bed WxH to force splits")
    args = ap.parse_args()

    from kirigami_fab import parse_surface, solve
    from kirigami_fab.fabrication import load_material
    from kirigami_fab.io.export import export_sheets
    from kirigami_fab.fabrication.sheets import build_layout

    t = time.perf_counter()
    result = solve(parse_surface(args.surface), args.type)
    t_solve = time.perf_counter() - t
    print(f"{args.surface} {args.type}: {result.topology.n_faces} faces, solve {t_solve:.2f} s, converged={result.converged}")
    print(f"{'material':18s} {'sheets':>6s} {'parts':>5s} {'cut m':>7s} {'path m':>7s} {'job min':>7s} "
          f"{'unlab':>5s} {'layout s':>8s} {'export s':>8s}")
    for name in args.materials.split(","):
        mat = load_material(name)
        if args.bed:
            w, h = (float(v) for v in args.bed.split("x"))
            mat = mat.with_options(layout={"bed_width": w, "bed_height": h})
        t = time.perf_counter()
        layout = build_layout(result, mat)
        t_layout = time.perf_counter() - t
        with tempfile.TemporaryDirectory() as tmp:
            t = time.perf_counter()
            m = export_sheets(result, mat, f"{tmp}/out", reproducible=True)
            t_export = time.perf_counter() - t
        unl = sum(len(p.unlabelled) for p in layout.parts)
        print(f"{name:18s} {len(m['sheets']):6d} {len(m['parts']):5d} {m['through_cut_length_mm'] / 1000:7.2f} "
              f"{m['total_cut_length_mm'] / 1000:7.2f} {m['estimated_job_seconds'] / 60:7.1f} {unl:5d} "
              f"{t_layout:8.2f} {t_export:8.2f}")


if __name__ == "__main__":
    main()
