"""Time of the collision check of the folded M (issue 3) at |F_M| ~ 5k, 20k, 50k.

    .venv/bin/python benchmarks/collision_bench.py [--sizes 5k,20k,50k]

B boxes on a flat grid (exact M, many coplanar tops, every neighbour pair shares a vertex or an
edge) and the same M wrapped onto a cylinder (boxes outward: no collisions) and, at 5k, into it
(boxes inward, radius 0.7 edges: every box crosses its neighbours). Prints |F_M|, the number of
candidate triangle pairs (bounding boxes overlap), the time and the colliding face pairs.

Measured on the 2 shared cores of the dev machine (other jobs running), with the check as it was
before the grid broad phase and the compiled pre-test (issue 13; the old check is the reference in
tests/solver/test_collision.py; same run at load 9, 5k flat: 22.1 s old, 5.4 s numpy path, 0.42 s
compiled):

     size   |F_M|    shape     pairs  seconds colliding
       5k    5120     flat    362952     1.30         0
       5k    5120  outward    362952     1.32         0
       5k    5120   inward   2105732    16.56     19488
      20k   19845     flat   1425384     5.81         0
      20k   19845  outward   1425384     4.85         0
      50k   50000     flat   3609272    12.37         0
      50k   50000  outward   3609272    22.28         0

About 3.5 us per candidate pair then.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from kirigami_fab.solver import collision
from kirigami_fab.testing import flat_box_kirigami

# |F_M| = 5 per base face for B: grid faces per side
SIZES = {"5k": 32, "20k": 63, "50k": 100}


def wrap(M: np.ndarray, radius: float) -> np.ndarray:
    """Bend the xy-plane around a cylinder of axis y (radius < 0: boxes inward)."""
    x, y, z = M.T
    r = abs(radius) + np.sign(radius) * z
    a = (x - x.mean()) / abs(radius)
    return np.column_stack([r * np.sin(a), y, r * np.cos(a)])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="5k,20k,50k")
    args = parser.parse_args()
    print(f"{'size':>5} {'|F_M|':>7} {'shape':>8} {'pairs':>9} {'seconds':>8} {'colliding':>9}")
    for size in args.sizes.split(","):
        n = SIZES[size]
        r = flat_box_kirigami(n, n, "B")
        edge = 20.0
        shapes = [("flat", r.M), ("outward", wrap(r.M, n * edge / 2))]
        if size == "5k":            # every box collides: one size shows the cost of many hits
            shapes.append(("inward", wrap(r.M, -0.7 * edge)))
        for shape, M in shapes:
            cls, face, p = collision._triangles(collision.class_points(M, r.topology), r.topology)
            pairs = len(collision._candidate_pairs(p, face))
            start = time.perf_counter()
            found = collision.find_collisions(M, r.topology)
            seconds = time.perf_counter() - start
            print(f"{size:>5} {r.topology.n_faces:>7} {shape:>8} {pairs:>9} {seconds:>8.2f} {found.count:>9}")


if __name__ == "__main__":
    main()
