"""Seamless base meshes vs the one-chart generator: watertightness, irregular vertices, solves.

    .venv/bin/python benchmarks/seams_bench.py [--faces 160]

For closed and ring-shaped sample surfaces and caps of growing opening, prints per generator
mode (seams open | close with singularities as slits | close with singularities as vertices):
quads, boundary loops, Euler characteristic, irregular interior vertices, cut polylines, the
seamless map's transition error, generation time, and whether B and CB solves with the
generator's cuts converge (the first failed criterion otherwise).
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from kirigami_fab.errors import DesignError
from kirigami_fab.mesh import samples as S
from kirigami_fab.basemesh.remesh import generate_base_mesh
from kirigami_fab import SolveOptions, solve

CASES = {
    "closed torus (principal)": (S.closed_torus, "principal"),
    "icosphere (arap)": (S.icosphere, "arap"),
    "torus band R300 (principal)": (lambda: S.torus_band(R=300.0, r=30.0, half_angle_deg=40.0), "principal"),
    "torus band R80 (principal)": (lambda: S.torus_band(R=80.0, r=30.0, half_angle_deg=30.0), "principal"),
    "cap 60 (arap)": (S.sphere_cap, "arap"),
    "cap 90 (arap)": (lambda: S.sphere_cap(opening_deg=90, n=36), "arap"),
    "cap 110 (arap)": (lambda: S.sphere_cap(opening_deg=110, n=36), "arap"),
}
MODES = (("open", "slits"), ("close", "slits"), ("close", "vertices"))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--faces", type=int, default=160)
    args = parser.parse_args(argv)
    print(f"{'surface':30s} {'mode':15s} {'F':>4s} {'loops':>5s} {'chi':>4s} {'irreg':>5s} {'cuts':>4s} "
          f"{'seam err':>8s} {'gen s':>6s}  B / CB")
    for name, (make, field) in CASES.items():
        surface = make()
        reference = (np.asarray(surface.vertices), np.asarray(surface.faces))
        for seams, singularities in MODES:
            mode = f"{seams}/{singularities}" if seams == "close" else "open"
            t = time.perf_counter()
            try:
                r = generate_base_mesh(surface, field=field, faces=args.faces, seams=seams,
                                       singularities=singularities)
            except DesignError as exc:
                print(f"{name:30s} {mode:15s} no mesh: {exc}")
                continue
            seconds = time.perf_counter() - t
            m = r.mesh
            irregular = int(np.count_nonzero(m.valence[~m.boundary_vertices] != 4))
            outcome = []
            for kind in ("B", "CB"):
                try:
                    res = solve(m, kind, SolveOptions(reference=reference, cuts=list(r.cuts) or None))
                    outcome.append("ok" if res.converged else res.failed[0])
                except DesignError as exc:
                    outcome.append(f"refused: {str(exc)[:40]}")
            print(f"{name:30s} {mode:15s} {m.n_faces:4d} {m.n_boundary_loops:5d} {m.euler_characteristic:4d} "
                  f"{irregular:5d} {len(r.cuts):4d} {r.seam_residual:8.1e} {seconds:6.1f}  {' / '.join(outcome)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
