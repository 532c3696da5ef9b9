"""Base meshes from triangle surfaces: quality and time per field, surface and size.

    .venv/bin/python benchmarks/base_mesh_bench.py [--faces 256 1024] [--solve]

Prints, for the sample surfaces of the tests (sphere cap, torus patch, noisy scan) and every
field, the orthogonality (midline angle deviation), planarity, conjugacy (angle to the
principal directions; for the noisy scan measured against the noise-free surface; for the
torus also against the analytic directions), distance to the input and the time per stage.
With --solve it also solves B and CB kirigami on the base meshes
and prints the total hole area of M-bar (ARAP field vs a plain guide field, Fig. 14).
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from kirigami_fab.geometry.holes import total_hole_area
from kirigami_fab.mesh import samples
from kirigami_fab.basemesh.quality import Reference, net_quality, torus_misalignment
from kirigami_fab.basemesh.remesh import generate_base_mesh


def sheet_area(result) -> float:
    """Total area of the faces of M-bar (the material of the sheet, holes excluded)."""
    p = np.asarray(result.Mbar)[np.asarray(result.faces)]
    d1, d2 = p[:, 2] - p[:, 0], p[:, 3] - p[:, 1]
    return float(0.5 * np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]).sum())


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--faces", type=int, nargs="+", default=[256, 1024])
    parser.add_argument("--solve", action="store_true")
    parser.add_argument("--height", type=float, nargs="+", default=[0.3, 0.15],
                        help="box heights (fraction of the edge) for the solves")
    args = parser.parse_args(argv)
    surfaces = {"sphere_cap": samples.sphere_cap(), "torus_patch": samples.torus_patch(),
                "noisy_scan": samples.noisy_scan()}
    clean = Reference(samples.noisy_scan(noise=0.0, n=100))
    print(f"{'surface':12s} {'field':9s} {'N':>5s} {'quads':>5s} {'orth max/mean deg':>18s} {'planarity max':>13s} "
          f"{'conj avg/p95 deg':>16s} {'torus-exact avg/max':>19s} {'Pr-Err':>8s} {'sing':>4s} {'cut':>4s} "
          f"{'field s':>7s} {'param s':>7s} {'opt s':>6s} {'total s':>7s}")
    meshes = {}
    for n in args.faces:
        for name, surface in surfaces.items():
            for field in ("principal", "arap", "guide"):
                r = generate_base_mesh(surface, field=field, faces=n)
                meshes[(name, field, n)] = r
                q = r.quality
                conj = net_quality(r.mesh, clean) if name == "noisy_scan" else q
                conj_text = "n/a (umbilic)" if conj.conjugacy_coverage < 0.05 else \
                    f"{conj.conjugacy_avg:.2f}/{conj.conjugacy_p95:.2f}"
                exact = ""
                if name == "torus_patch":
                    a = torus_misalignment(r.mesh)
                    exact = f"{a.mean():.2f}/{a.max():.2f}"
                s = r.seconds
                print(f"{name:12s} {field:9s} {n:5d} {q.n_faces:5d} {q.angle_dev_max:8.3f}/{q.angle_dev_mean:<9.3f} "
                      f"{q.planarity_max:13.2e} {conj_text:>16s} {exact:>19s} {q.surface_err_max:8.1e} "
                      f"{r.singularities:4d} {r.cut_edges:4d} {s['field']:7.2f} {s['parametrise']:7.2f} "
                      f"{s['optimise']:6.2f} {s['total']:7.2f}")
    if args.solve:
        from kirigami_fab import SolveOptions, solve

        print("\nsolves (hole area = total area of the M-bar holes, mm^2; per surface = / area of B; "
              "sheet = M-bar face area / area of B)")
        for (name, field, n), r in meshes.items():
            for kind, height in ((k, h) for k in ("B", "CB") for h in args.height):
                t = time.perf_counter()
                res = solve(r.mesh, kind, SolveOptions(height=height))
                m = res.metrics
                area = float(r.mesh.face_areas.sum())
                holes = total_hole_area(res)
                print(f"{name:12s} {field:9s} {n:5d} {kind:2s} h={height:<4g} converged={res.converged!s:5s} "
                      f"L-Err {m.l_err:.1e} Pl {m.planarity_max:.1e} Pr {m.surface_err_max:.1e} "
                      f"hole area {holes:9.1f} per surface {holes / area:.4f} "
                      f"sheet {sheet_area(res) / area:.3f}  {time.perf_counter() - t:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
