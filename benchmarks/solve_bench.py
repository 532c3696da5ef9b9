"""Time to converge at the paper's Fig. 17 sizes (|V_M| ~ 4k, 10k, 50k) and the metrics, beside the
paper's figures and, at the smallest size, beside scipy.optimize.least_squares on the same problem.

    .venv/bin/python benchmarks/solve_bench.py [--sizes 4k,10k,50k] [--surface torus] [--no-scipy]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from kirigami_fab import build_problem, parse_surface, solve

# |V_M|: grid faces per side for a B kirigami (|V_M| = 2|E| + 4|F|, about 8 n^2)
SIZES = {"4k": 22, "10k": 35, "50k": 79}
PAPER = {"4k": ("Fig. 2", 3.9e3, 3.7, 5.9e-6, 9.2e-4), "10k": ("Fig. 1", 10e3, 17.0, 3.7e-6, 6.6e-4),
         "50k": ("Fig. 12", 50e3, 115.0, 4.9e-6, 3.0e-4)}


def scipy_reference(surface: str, n: int, kind: str):
    """The problem the solver's LM solves (build_problem: every energy block of the kind, at its
    initial guess) solved by scipy.optimize.least_squares (trf, lsmr, sparse J)."""
    import scipy.sparse as sp
    from scipy.optimize import least_squares

    from kirigami_fab.solver.verify import edge_length_error, face_planarity

    problem = build_problem(parse_surface(f"{surface}:n={n}"), kind)
    least_squares_problem = problem.least_squares

    def fun(x):
        r, rl, _ = least_squares_problem.evaluate(x)
        return np.concatenate([r, rl])

    def jac(x):
        _, _, J = least_squares_problem.evaluate(x)
        return sp.vstack([J, least_squares_problem.A_eff]).tocsr()

    t = time.perf_counter()
    out = least_squares(fun, problem.x0, jac=jac, method="trf", tr_solver="lsmr", max_nfev=50, xtol=1e-14,
                        ftol=1e-14)
    elapsed = time.perf_counter() - t
    M, Mbar = problem.positions(out.x)
    return (elapsed, out.nfev, edge_length_error(M, Mbar, problem.topology.edges),
            float(face_planarity(M, problem.topology.faces, problem.scale).max()))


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
