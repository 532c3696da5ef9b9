"""`base` on a scan-sized input: seconds per phase and the quad count asked for against the count got.

    .venv/bin/python benchmarks/base_bench.py [--triangles 150000] [--faces 300] [--inputs scan,clean,head]

The inputs are made here, reproducibly (fixed seeds), at about ``--triangles`` triangles:

- ``scan``: the sample noisy height field (saddle and bump, normal noise 0.3 % of its size),
  the kind of surface a scanner or phone photogrammetry returns;
- ``clean``: the same field without noise (a dense CAD export);
- ``head``: a head-like closed-top patch (an ellipsoidal dome with a nose bump and brow ridge,
  noise 0.1 %), triangulated on a jittered polar grid.

Each row: the input check the reader runs (``check_tri_surface``), then ``generate_base_mesh``
with its phases (decimate = roughness + quadric decimation of the input, prepare = the
smoothed references, field, cut, parametrise, optimise, cuts), quads asked / got, the surface
error on the input, and the load average. Times are wall-clock: compare rows of one run.
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np

PHASES = ("decimate", "prepare", "field", "cut", "parametrise", "optimise", "cuts")


def head_patch(n: int, noise: float = 0.001, seed: int = 0):
    """A head-like dome: an ellipsoid cap (top and face), a nose bump and a brow ridge."""
    from kirigami_fab.mesh.trisurface import TriSurface

    rng = np.random.default_rng(seed)
    rings, per_ring = n, 2 * n
    r = np.linspace(0.0, 1.0, rings + 1)[1:]
    t = np.linspace(0.0, 2 * np.pi, per_ring, endpoint=False)
    R, T = np.meshgrid(r, t, indexing="ij")
    T = T + rng.uniform(-0.3, 0.3, T.shape) * (2 * np.pi / per_ring)
    polar = 0.45 * np.pi * R                        # down to 81 deg from the crown
    x, y, z = 80 * np.sin(polar) * np.cos(T), 95 * np.sin(polar) * np.sin(T), 110 * np.cos(polar)
    front = np.clip(np.cos(T), 0, None) ** 4 * np.sin(polar) ** 2
    x = x + 18 * front * np.exp(-((polar - 1.0) / 0.12) ** 2)           # nose
    x = x + 6 * front * np.exp(-((polar - 0.8) / 0.06) ** 2)            # brow ridge
    V = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    V = np.vstack([[0.0, 0.0, 110.0], V])
    V = V + noise * 200 * rng.standard_normal(V.shape)
    idx = 1 + np.arange(rings * per_ring).reshape(rings, per_ring)
    nxt = np.roll(idx, -1, axis=1)
    fan = np.column_stack([np.zeros(per_ring, dtype=np.int64), idx[0], nxt[0]])
    a, b, c, d = idx[:-1], nxt[:-1], nxt[1:], idx[1:]
    quads = np.stack([np.stack([a, d, c], -1), np.stack([a, c, b], -1)], axis=2).reshape(-1, 3)
    return TriSurface(V, np.vstack([fan, quads]), name="head_patch", source="benchmark head_patch")


def make_input(kind: str, triangles: int):
    from kirigami_fab.mesh import samples

    if kind == "head":
        n = int(round(np.sqrt(triangles / 4)))
        return head_patch(n)
    n = int(round(np.sqrt(triangles / 2))) + 1
    return samples.noisy_scan(n=n, noise=0.003 if kind == "scan" else 0.0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--triangles", type=int, default=150_000)
    ap.add_argument("--faces", type=int, default=300)
    ap.add_argument("--inputs", default="scan,clean,head")
    args = ap.parse_args()

    from kirigami_fab.basemesh.remesh import generate_base_mesh
    from kirigami_fab.mesh.trisurface import TriSurface, check_tri_surface

    print(f"load average {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    print(f"{'input':6s} {'triangles':>9s} {'check':>6s} " + " ".join(f"{p[:8]:>8s}" for p in PHASES) +
          f" {'total':>7s} {'asked':>5s} {'got':>5s} {'dev %':>6s} {'Pr-Err':>8s} {'load':>5s}")
    for kind in args.inputs.split(","):
        surface = make_input(kind, args.triangles)
        t = time.perf_counter()
        fresh = TriSurface(np.array(surface.vertices), np.array(surface.faces), name=surface.name)   # no cached edges
        check_tri_surface(fresh)
        t_check = time.perf_counter() - t
        t = time.perf_counter()
        r = generate_base_mesh(fresh, faces=args.faces)
        total = time.perf_counter() - t
        got = r.mesh.n_faces
        print(f"{kind:6s} {surface.n_faces:9d} {t_check:6.2f} " + " ".join(f"{r.seconds.get(p, 0.0):8.2f}" for p in PHASES)
              + f" {total:7.2f} {args.faces:5d} {got:5d} {100 * (got - args.faces) / args.faces:6.1f} "
              f"{r.quality.surface_err_max:8.1e} {os.getloadavg()[0]:5.2f}", flush=True)


if __name__ == "__main__":
    main()
