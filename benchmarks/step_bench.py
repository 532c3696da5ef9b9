"""Time the thick-plate STEP export on a Fig. 1-size design (about 6k faces of M).

    .venv/bin/python benchmarks/step_bench.py                 # 35 x 35 flat-grid B kirigami, 6125 faces
    .venv/bin/python benchmarks/step_bench.py --surface enneper:n=35 --kind B   # through the solver
    .venv/bin/python benchmarks/step_bench.py --check         # also re-read both files and BRepCheck them

Prints the time of each stage (plates, corner relief, STEP per file, interference) and the
interference figures, for the native writer or (--writer occ) OpenCascade's. Target: the whole export <= 30 s on the project's 2-core machine.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=35, help="grid size n x n of the flat-grid design (default 35)")
    parser.add_argument("--kind", default="B", choices=["B", "CB"])
    parser.add_argument("--sf", type=float, default=0.5, help="top size factor of the flat-grid design (0: pyramids)")
    parser.add_argument("--surface", help="solve this built-in surface instead of the flat grid")
    parser.add_argument("--thickness", type=float, default=1.5)
    parser.add_argument("--side", default="outside", choices=["outside", "inside"])
    parser.add_argument("--writer", default="native", choices=["native", "occ"],
                        help="native: direct B-rep writer (default); occ: OpenCascade's STEP writer")
    parser.add_argument("--check", action="store_true", help="re-read the files and run BRepCheck (slow)")
    args = parser.parse_args(argv)

    from kirigami_fab.fabrication import plate_joints
    from kirigami_fab.io import step

    t0 = time.perf_counter()
    if args.surface:
        from kirigami_fab import parse_surface, solve

        result = solve(parse_surface(args.surface), args.kind)
        print(f"solve: {time.perf_counter() - t0:.1f} s -- {result.summary()}")
    else:
        from kirigami_fab.testing import flat_box_kirigami

        result = flat_box_kirigami(args.n, args.n, kind=args.kind, sf=args.sf)
    print(f"design: {result.kind}, {result.topology.n_faces} faces of M, load average {os.getloadavg()[0]:.2f} "
          f"on {os.cpu_count()} cores")

    t = time.perf_counter()
    recipe = plate_joints.plate_recipe(result.M, result.Mbar3, result.topology, args.thickness, side=args.side)
    t_recipe = time.perf_counter() - t
    t = time.perf_counter()
    _, bevelled = plate_joints.relieve_corners(result.M, result.topology, recipe)
    t_relief = time.perf_counter() - t
    print(f"plates: recipe {t_recipe:.2f} s, corner relief {t_relief:.2f} s ({bevelled} cut ends bevelled)")

    t_import = time.perf_counter()
    step._occ()
    print(f"import OCP: {time.perf_counter() - t_import:.2f} s")

    with tempfile.TemporaryDirectory() as out:
        t = time.perf_counter()
        entry = step.write_step(result, args.thickness, out, side=args.side, writer=args.writer)
        total = time.perf_counter() - t
        sizes = {name: (Path(out) / name).stat().st_size / 1e6 for name in entry["files"].values()}
        print(f"write_step: {total:.1f} s total (target <= 30 s); stages {entry['seconds']}")
        print(f"  {entry['plates']} plates, skipped {len(entry['skipped_faces'])}, files "
              + ", ".join(f"{k} {v:.1f} MB" for k, v in sizes.items()))
        inter = entry["interference"]
        print(f"  interference: {inter['overlap_volume']:.3e} mm^3 = {inter['overlap_relative']:.2e} of "
              f"{inter['plate_volume']:.4g} mm^3, {inter['pairs_checked']} candidate pairs, worst "
              f"{inter['worst_pairs'][:3]}")
        if args.check:
            for name in entry["files"].values():
                t = time.perf_counter()
                solids = step.read_step(Path(out) / name)
                report = step.solid_report(solids)
                print(f"  {name}: {len(solids)} solids, {int(report['valid'].sum())} valid (BRepCheck), volume "
                      f"{report['volumes'].sum():.6g}, read + check {time.perf_counter() - t:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
