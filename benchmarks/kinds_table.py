"""A table like the paper's Fig. 17 for every kind of kirigami: sizes, time, L-Err, Pl-Err, Pr-Err,
collisions and the verdict, on built-in analytic surfaces.

    .venv/bin/python benchmarks/kinds_table.py [--n 16] [--surfaces ellipsoid,torus] [--kinds C,support]
        [--json metrics.json]

``--json`` also writes every row's metrics (and a SHA-256 of the solved M and M-bar, to check that a
change leaves the results bit for bit the same) to a file; benchmarks/compare_kinds.py compares two.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import time
import warnings

import numpy as np

from kirigami_fab import SolveOptions, parse_surface, solve
from kirigami_fab.kinds import kind_names

#: every registered kind, each followed by its variants of the table; then CB with pyramid boxes
VARIANTS = {"double": [{"hexagons": True}]}
KINDS = [row for name in kind_names() for row in [(name, {})] + [(name, v) for v in VARIANTS.get(name, [])]] \
    + [("CB", {"pyramid": True})]


def label(kind: str, options: dict) -> str:
    return kind + "".join(f"+{k}" for k, v in options.items() if v)


def row_metrics(name: str, surface: str, n: int, result) -> dict:
    """The figures of one row that must not change when the maths does not (timings left out)."""
    m = result.metrics
    digest = hashlib.sha256(np.ascontiguousarray(result.M, dtype=np.float64).tobytes()
                            + np.ascontiguousarray(result.Mbar, dtype=np.float64).tobytes()).hexdigest()
    return {"kind": name, "surface": surface, "n": n, "converged": bool(result.converged),
            "iterations": int(result.iterations), "w_fair": float(result.parameters["w_fair"]),
            "failed": list(result.failed), "metrics": m.as_dict(), "sha256_M_Mbar": digest}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--n", type=int, default=16, help="faces per side of the base grid (default 16)")
    parser.add_argument("--surfaces", default="ellipsoid,torus,revolution,enneper")
    parser.add_argument("--kinds", default=None, help="comma-separated subset of the kinds (labels as printed)")
    parser.add_argument("--proximity", default="plane", choices=["plane", "surface"])
    parser.add_argument("--json", default=None, help="also write the rows' metrics to this JSON file")
    args = parser.parse_args()
    rows = []
    wanted = None if args.kinds is None else set(args.kinds.split(","))
    header = (f"{'kind':16s} {'surface':11s} {'|V_B|':>6s} {'|V_M|':>6s} {'|F_M|':>6s} {'w_fair':>7s} {'T [s]':>6s} "
              f"{'it':>4s} {'L-Err':>8s} {'Pl-Err max/av.':>17s} {'Pr-Err max/av.':>17s} {'coll':>4s}  verdict")
    print(header)
    print("-" * len(header))
    for kind, options in KINDS:
        name = label(kind, options)
        if wanted is not None and name not in wanted:
            continue
        for surface in args.surfaces.split(","):
            design = parse_surface(f"{surface}:n={args.n}")
            start = time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                r = solve(design, kind, SolveOptions(proximity=args.proximity, **options))
            seconds = time.perf_counter() - start
            m, t = r.metrics, r.topology
            verdict = "converged" if r.converged else "FAILED: " + "; ".join(f.split(" (")[0] for f in r.failed)
            print(f"{name:16s} {surface:11s} {t.n_base_vertices:6d} {int(t.closing_classes.max()) + 1:6d} "
                  f"{t.n_faces:6d} {r.parameters['w_fair']:7.0e} {seconds:6.2f} {r.iterations:4d} {m.l_err:8.1e} "
                  f"{m.planarity_max:8.1e}/{m.planarity_avg:8.1e} {m.surface_err_max:8.1e}/{m.surface_err_avg:8.1e} "
                  f"{m.colliding_pairs:4d}  {verdict}", flush=True)
            rows.append(row_metrics(name, surface, args.n, r))
            if args.json:
                with open(args.json, "w", encoding="utf-8") as out:
                    json.dump({"proximity": args.proximity, "rows": rows}, out, indent=1)
    print("\n|V_M| counts the vertices of the folded M (closing classes merged), as the paper's table does;"
          "\nPl-Err: diagonal distance / mean edge length; Pr-Err: base-vertex distance / bbox diagonal.")


if __name__ == "__main__":
    main()
