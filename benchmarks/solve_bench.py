"""Time to converge at the paper's Fig. 17 sizes (|V_M| ~ 4k, 10k, 50k) and the metrics, beside the
paper's figures and, at the smallest size, beside scipy.optimize.least_squares on the same problem.

    .venv/bin/python benchmarks/solve_bench.py [--sizes 4k,10k,50k] [--surface torus] [--no-scipy]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from kirigami_fab import parse_surface, solve

# |V_M|: grid faces per side for a B kirigami (|V_M| = 2|E| + 4|F|, about 8 n^2)
SIZES = {"4k": 22, "10k": 35, "50k": 79}
PAPER = {"4k": ("Fig. 2", 3.9e3, 3.7, 5.9e-6, 9.2e-4), "10k": ("Fig. 1", 10e3, 17.0, 3.7e-6, 6.6e-4),
         "50k": ("Fig. 12", 50e3, 115.0, 4.9e-6, 3.0e-4)}


def scipy_reference(surface: str, n: int, kind: str):
    """The same E_iso + fairness + proximity problem solved by scipy.optimize.least_squares (trf, lsmr)."""
    from scipy.optimize import least_squares

    from kirigami_fab.mesh.combinatorics import polyline_triples
    from kirigami_fab.solver.correspondence import base_correspondence
    from kirigami_fab.solver.energies.fairness import fairness_block
    from kirigami_fab.solver.energies.isometry import isometry_block
    from kirigami_fab.solver.energies.proximity import proximity_block
    from kirigami_fab.solver.initialization import initial_kirigami
    from kirigami_fab.solver.lm import LeastSquaresProblem
    from kirigami_fab.solver.unknowns import Unknowns
    from kirigami_fab.solver.verify import edge_length_error, face_planarity
    from kirigami_fab.kinds import build_topology
    import scipy.sparse as sp

    base = parse_surface(f"{surface}:n={n}").base_mesh()
    topology = build_topology(base, kind)
    sf = np.full(base.n_faces, 0.5)
    corr = base_correspondence(base, topology.box_faces, sf)
    M0, Mbar0 = initial_kirigami(topology, base.faces, np.asarray(base.vertices), corr.Bbar, corr.eta2, sf)
    classes = topology.closing_classes
    nc = int(classes.max()) + 1
    Mc = np.zeros((nc, 3))
    np.add.at(Mc, classes, M0)
    Mc /= np.bincount(classes)[:, None]
    unknowns = Unknowns((("M", nc, 3), ("Mbar", topology.n_vertices, 2)))
    s = base.mean_edge_length
    rep = topology.base_vertex_class
    iso = isometry_block(unknowns, topology.faces, classes, s)
    fair = fairness_block(unknowns, polyline_triples(base), classes[rep], topology.base_vertex, base.n_vertices, s, 1e-10)
    prox = proximity_block(unknowns, classes[rep], np.asarray(base.vertices), np.asarray(base.vertex_normals), s, 1e-2)
    problem = LeastSquaresProblem(unknowns.size, [iso], [fair, prox])

    def fun(x):
        r, rl, _ = problem.evaluate(x)
        return np.concatenate([r, rl])

    def jac(x):
        _, _, J = problem.evaluate(x)
        return sp.vstack([J, problem.A_eff]).tocsr()

    x0 = unknowns.pack(M=Mc, Mbar=Mbar0)
    t = time.perf_counter()
    out = least_squares(fun, x0, jac=jac, method="trf", tr_solver="lsmr", max_nfev=50, xtol=1e-14, ftol=1e-14)
    elapsed = time.perf_counter() - t
    M = unknowns.view(out.x, "M")[classes]
    Mbar = unknowns.view(out.x, "Mbar")
    return elapsed, out.nfev, edge_length_error(M, Mbar, topology.edges), float(face_planarity(M, topology.faces, s).max())


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--sizes", default="4k,10k,50k")
    parser.add_argument("--surface", default="torus")
    parser.add_argument("--type", default="B")
    parser.add_argument("--no-scipy", action="store_true")
    args = parser.parse_args()
    print(f"{'size':>5} {'|V_B|':>6} {'|V_M|':>7} {'|F_M|':>7} {'T total':>8} {'T LM':>7} {'iters':>5} "
          f"{'L-Err':>8} {'Pl-Err':>8} {'Pr-Err':>8} conv  | paper: fig, |V_M|, T, L-Err, Pl-Err")
    for size in args.sizes.split(","):
        n = SIZES[size]
        t, c = time.perf_counter(), time.process_time()
        result = solve(parse_surface(f"{args.surface}:n={n}"), args.type)
        total, cpu = time.perf_counter() - t, time.process_time() - c
        m = result.metrics
        lm_time = result.parameters["timings"].get("total", float("nan"))
        fig, pv, pt, pl, pp = PAPER[size]
        print(f"{size:>5} {result.topology.n_base_vertices:>6} {result.topology.n_vertices:>7} {result.topology.n_faces:>7} "
              f"{total:>8.2f} {lm_time:>7.2f} {result.iterations:>5} {m.l_err:>8.1e} {m.planarity_max:>8.1e} "
              f"{m.surface_err_max:>8.1e} {str(result.converged):>5} | {fig}, {pv:.0f}, {pt} s, {pl:.1e}, {pp:.1e}",
              flush=True)
        print(f"       backend {result.parameters['backend']}; CPU {cpu:.2f} s (2 cores: CPU/wall shows the machine's load); "
              f"LM phases {result.parameters['timings']}", flush=True)
    if not args.no_scipy:
        size = args.sizes.split(",")[0]
        elapsed, nfev, l_err, pl = scipy_reference(args.surface, SIZES[size], args.type)
        print(f"scipy.optimize.least_squares (trf, lsmr, sparse J) at {size}: {elapsed:.2f} s, {nfev} evaluations, "
              f"L-Err {l_err:.1e}, Pl-Err {pl:.1e}")


if __name__ == "__main__":
    main()
