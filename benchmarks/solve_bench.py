"""Time to converge at the paper's Fig. 17 sizes (|V_M| ~ 4k, 10k, 50k) for B and CB on three
surfaces, beside the paper's figures; the fitted growth exponent of the total time over |V_M|;
and, at the smallest size, scipy.optimize.least_squares on the same problem.

    python benchmarks/solve_bench.py [--quick] [--sizes 4k,10k,50k] [--types B,CB]
                                     [--surfaces torus,revolution,ellipsoid] [--no-scipy]

``--quick``: 4k and 10k only, scipy on the torus only. Every row prints the solve's phase
timings (result.timings) so the slow phase is visible; "T LM" is the joint optimisation (lm_*
phases and the stage's own "lm" time), without correspondence and prefit. The first solve of a
fresh install also compiles the collision kernel (numba, cached afterwards). Times are wall-clock on whatever machine
runs it: compare rows of one run, and read them beside the load printed at the top. "CPU" is the
process's CPU seconds over the solve (all its threads): on a machine shared with other jobs it
moves less than the wall clock, so compare it between runs at different loads.
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np

from kirigami_fab import SolveOptions, build_problem, parse_surface, solve

# grid faces per side: |V_M| = 2|E| + 4|F| (about 8 n^2) for B, about 4 n^2 for CB
SIZES = {"B": {"4k": 22, "10k": 35, "50k": 79}, "CB": {"4k": 32, "10k": 50, "50k": 110}}
# Fig. 17: figure, |V_M|, seconds (C++, TAUCS, one core, 10 iterations), L-Err, Pl-Err
PAPER = {"4k": ("Fig. 2", 3.9e3, 3.7, 5.9e-6, 9.2e-4), "10k": ("Fig. 1", 10e3, 17.0, 3.7e-6, 6.6e-4),
         "50k": ("Fig. 12", 50e3, 115.0, 4.9e-6, 3.0e-4)}
PHASES = ("topology", "flatten", "correspondence", "init", "blocks", "prefit", "lm_setup", "lm_analyse",
          "lm_assemble", "lm_factor", "lm_solve", "lm", "verify", "collisions")


def scipy_reference(surface: str, n: int, kind: str, max_nfev: int = 50):
    """The problem the solver's LM solves (build_problem: every energy block of the kind, at its
    initial guess) solved by scipy.optimize.least_squares (trf, lsmr, sparse J)."""
    from scipy.optimize import least_squares
    import scipy.sparse as sp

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
    out = least_squares(fun, problem.x0, jac=jac, method="trf", tr_solver="lsmr", max_nfev=max_nfev, xtol=1e-14,
                        ftol=1e-14)
    elapsed = time.perf_counter() - t
    M, Mbar = problem.positions(out.x)
    return (elapsed, out.nfev, edge_length_error(M, Mbar, problem.topology.edges),
            float(face_planarity(M, problem.topology.faces, problem.scale).max()))


def phase_timings(result) -> dict:
    """The solve's phase timings (result.timings; older results: the LM's own dict)."""
    timings = getattr(result, "timings", None)
    if timings is None:
        timings = result.parameters.get("timings", {})
    return dict(timings)


def growth_exponent(sizes, seconds) -> float:
    """Least-squares slope of log(seconds) over log(size)."""
    if len(sizes) < 2:
        return float("nan")
    return float(np.polyfit(np.log(sizes), np.log(seconds), 1)[0])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="4k and 10k only; scipy on the torus only")
    parser.add_argument("--sizes", default=None)
    parser.add_argument("--types", default="B,CB")
    parser.add_argument("--surfaces", default="torus,revolution,ellipsoid")
    parser.add_argument("--no-scipy", action="store_true")
    parser.add_argument("--no-collisions", action="store_true", help="SolveOptions(collisions=False)")
    args = parser.parse_args()
    sizes = (args.sizes or ("4k,10k" if args.quick else "4k,10k,50k")).split(",")
    print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())} on {os.cpu_count()} cores", flush=True)
    if not args.no_collisions:
        from kirigami_fab.solver.collision import find_collisions
        from kirigami_fab.testing import flat_box_kirigami

        t = time.perf_counter()
        tiny = flat_box_kirigami(2, 2, "B")
        find_collisions(tiny.M, tiny.topology)
        print(f"collision kernel warm-up (numba import + compile, or cache load): {time.perf_counter() - t:.2f} s, "
              "not in the rows below", flush=True)
    print(f"{'type':>4} {'surface':>10} {'size':>4} {'|V_M|':>6} {'T total':>8} {'CPU':>6} {'T LM':>6} {'iters':>5} "
          f"{'L-Err':>8} {'Pl-Err':>8} {'Pr-Err':>8} {'conv':>5} | paper: fig, |V_M|, T, L-Err, Pl-Err", flush=True)
    growth = []
    for kind in args.types.split(","):
        for surface in args.surfaces.split(","):
            points = []
            for size in sizes:
                n = SIZES[kind][size]
                design = parse_surface(f"{surface}:n={n}")
                t, cpu = time.perf_counter(), time.process_time()
                result = solve(design, kind, SolveOptions(collisions=not args.no_collisions))
                total, cpu = time.perf_counter() - t, time.process_time() - cpu
                m = result.metrics
                timings = phase_timings(result)
                lm = sum(timings.get(k, 0.0) for k in ("lm_setup", "lm_analyse", "lm_assemble", "lm_factor",
                                                       "lm_solve", "lm")) \
                    if "lm_factor" in timings else timings.get("total", float("nan"))
                fig, pv, pt, pl, pp = PAPER[size]
                print(f"{kind:>4} {surface:>10} {size:>4} {result.topology.n_vertices:>6} {total:>8.2f} {cpu:>6.2f} {lm:>6.2f} "
                      f"{result.iterations:>5} {m.l_err:>8.1e} {m.planarity_max:>8.1e} {m.surface_err_max:>8.1e} "
                      f"{str(result.converged):>5} | {fig}, {pv:.0f}, {pt} s, {pl:.1e}, {pp:.1e}", flush=True)
                shown = {k: round(timings[k], 2) for k in PHASES if k in timings} or \
                    {k: round(v, 2) for k, v in timings.items()}
                print(f"{'':>16} backend {result.parameters['backend']}; phases {shown}", flush=True)
                points.append((result.topology.n_vertices, total, cpu))
            if len(points) > 1:
                counts, totals, cpus = zip(*points, strict=True)
                growth.append((kind, surface, growth_exponent(counts, totals), growth_exponent(counts, cpus)))
    for kind, surface, exponent, cpu_exponent in growth:
        print(f"growth {kind} {surface}: T total ~ |V_M|^{exponent:.2f}, CPU ~ |V_M|^{cpu_exponent:.2f} over "
              f"{sizes[0]}..{sizes[-1]} (paper: 3.7 s -> 115 s over 3.9k..50k, ^{np.log(115 / 3.7) / np.log(50 / 3.9):.2f})")
    if not args.no_scipy:
        size = sizes[0]
        for kind in args.types.split(","):
            for surface in (["torus"] if args.quick else args.surfaces.split(",")):
                n = SIZES[kind][size]
                elapsed, nfev, l_err, pl = scipy_reference(surface, n, kind)
                print(f"scipy.optimize.least_squares (trf, lsmr, sparse J), {kind} {surface} {size}: {elapsed:.2f} s, "
                      f"{nfev} evaluations, L-Err {l_err:.1e}, Pl-Err {pl:.1e}", flush=True)


if __name__ == "__main__":
    main()
