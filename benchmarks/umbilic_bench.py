"""C kirigami at a star umbilic (a valence-6 vertex of a principal net): one sheet against the
unfolding cut at the umbilic (kinds.needs.umbilic_cuts), on mesh.samples.principal_star_mesh.

    .venv/bin/python benchmarks/umbilic_bench.py [--k 3,5,7] [--reach 0.5]

Prints per k: the solve as one sheet and cut (L-Err, Pl-Err, verdict, iterations, seconds), the
number of sheets, and the hole angle excess at the umbilic and at the other inner vertices.
"""
from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

from kirigami_fab import SolveOptions, solve
from kirigami_fab.geometry.gauss_bonnet import hole_angle_excess
from kirigami_fab.mesh.samples import principal_star_mesh, principal_star_reference
from kirigami_fab.solver.correspondence import vertex_pieces


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--k", default="3,5,7", help="quads per sector side (comma-separated)")
    parser.add_argument("--reach", type=float, default=0.5, help="|z| of the spoke ends on the surface")
    args = parser.parse_args()
    header = (f"{'k':>2s} {'unfolding':10s} {'|F_M|':>6s} {'T [s]':>6s} {'it':>5s} {'L-Err':>8s} {'Pl-Err':>8s} "
              f"{'sheets':>6s} {'excess umbilic':>14s} {'others max':>10s}  verdict")
    print(header)
    print("-" * len(header))
    for k in (int(x) for x in args.k.split(",")):
        mesh, reference = principal_star_mesh(k, reach=args.reach), principal_star_reference(k, reach=args.reach)
        for label, cut in (("one sheet", False), ("cut", True)):
            start = time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                r = solve(mesh, "C", SolveOptions(reference=reference, umbilic_cuts=cut))
            seconds = time.perf_counter() - start
            excess = np.degrees(hole_angle_excess(r))
            on_cut = np.zeros(len(excess), dtype=bool)
            on_cut[[v for line in r.parameters.get("cuts", []) for v in line]] = True
            others = excess[~np.isnan(excess) & ~on_cut]
            others = others[1:] if not cut else others          # uncut: the umbilic is vertex 0
            m = r.metrics
            sheets = np.unique(vertex_pieces(r.topology.faces, len(r.Mbar))).size
            verdict = "converged" if r.converged else "NOT converged: " + "; ".join(r.failed)[:60]
            print(f"{k:2d} {label:10s} {len(r.topology.faces):6d} {seconds:6.1f} {r.iterations:5d} {m.l_err:8.1e} "
                  f"{m.planarity_max:8.1e} {sheets:6d} {excess[0]:+13.2f}d {np.abs(others).max():9.1e}d  {verdict}",
                  flush=True)


if __name__ == "__main__":
    main()
