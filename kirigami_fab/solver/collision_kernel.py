"""Compiled broad phase and pre-test of the collision check (numba; collision.py falls back to numpy without it).

One pass over the grid cells enumerates the triangle pairs whose boxes overlap and drops those
the full test is sure to pass (see collision._may_intersect, the same rules); the survivors, a
small fraction, go through collision.triangle_pair_depth, which decides.
"""
from __future__ import annotations

import numpy as np

try:
    import numba
except ImportError:          # the numpy path in collision.py is used
    numba = None


def _inplane_may_overlap(p, n, ti, tj, scale2, limit):
    """False when one of the 6 in-plane edge normals (in ti's plane) separates the two triangles.

    Separation is to within ``limit``; this is the coplanar test of collision.triangle_pair_depth.
    """
    for t in (ti, tj):
        for k in range(3):
            ex = p[t, (k + 1) % 3, 0] - p[t, k, 0]
            ey = p[t, (k + 1) % 3, 1] - p[t, k, 1]
            ez = p[t, (k + 1) % 3, 2] - p[t, k, 2]
            ux = n[ti, 1] * ez - n[ti, 2] * ey
            uy = n[ti, 2] * ex - n[ti, 0] * ez
            uz = n[ti, 0] * ey - n[ti, 1] * ex
            norm = np.sqrt(ux * ux + uy * uy + uz * uz)
            if not norm > 1e-9 * scale2:
                continue
            ux, uy, uz = ux / norm, uy / norm, uz / norm
            amax, amin, bmax, bmin = -np.inf, np.inf, -np.inf, np.inf
            for v in range(3):
                qa = ux * p[ti, v, 0] + uy * p[ti, v, 1] + uz * p[ti, v, 2]
                qb = ux * p[tj, v, 0] + uy * p[tj, v, 1] + uz * p[tj, v, 2]
                amax, amin = max(amax, qa), min(amin, qa)
                bmax, bmin = max(bmax, qb), min(bmin, qb)
            if min(amax - bmin, bmax - amin) < limit:
                return False
    return True


def _survivors(key, owner, glo, origin, cell, dims, centre, half, radius, face, layer, cls, p, n, length,
               edge2, own, tol, margin, out_i, out_j, out_shared):
    """Fill out_* with the surviving pairs (i < j) and return how many there are (-1: out_* too small)."""
    count = 0
    m = len(key)
    start = 0
    while start < m:
        end = start
        while end < m and key[end] == key[start]:
            end += 1
        here = key[start]
        for a in range(start, end):
            ti = owner[a]
            for b in range(a + 1, end):
                tj = owner[b]
                if face[ti] == face[tj] or layer[ti] == layer[tj]:
                    continue
                # the pair is taken in the cell of the lower corner of the boxes' intersection
                cx = np.int64(np.floor((max(glo[ti, 0], glo[tj, 0]) - origin[0]) / cell))
                cy = np.int64(np.floor((max(glo[ti, 1], glo[tj, 1]) - origin[1]) / cell))
                cz = np.int64(np.floor((max(glo[ti, 2], glo[tj, 2]) - origin[2]) / cell))
                if (cx * dims[1] + cy) * dims[2] + cz != here:
                    continue
                slack = 1e-9 * (radius[ti] + radius[tj])
                if (abs(centre[ti, 0] - centre[tj, 0]) > half[ti, 0] + half[tj, 0] + slack
                        or abs(centre[ti, 1] - centre[tj, 1]) > half[ti, 1] + half[tj, 1] + slack
                        or abs(centre[ti, 2] - centre[tj, 2]) > half[ti, 2] + half[tj, 2] + slack):
                    continue
                shared = 0
                for u in range(3):
                    for v in range(3):
                        if cls[ti, u] == cls[tj, v]:
                            shared += 1
                            break
                scale2 = max(edge2[ti], edge2[tj])
                keep = shared < 2
                coplanar = True          # possibly coplanar for the full test
                surely_coplanar = True
                for side in range(2):
                    s, o = (ti, tj) if side == 0 else (tj, ti)
                    own_max = max(own[s, 0], max(own[s, 1], own[s, 2]))
                    own_min = min(own[s, 0], min(own[s, 1], own[s, 2]))
                    pmax = -np.inf
                    pmin = np.inf
                    height = 0.0
                    for v in range(3):
                        q = n[s, 0] * p[o, v, 0] + n[s, 1] * p[o, v, 1] + n[s, 2] * p[o, v, 2]
                        pmax = max(pmax, q)
                        pmin = min(pmin, q)
                        height = max(height, abs(q - own[s, 0]))
                    degenerate = not (length[s] > 1e-9 * scale2)
                    usable = (not degenerate) and (1.0 > 1e-9 * scale2)
                    if usable and min(own_max - pmin, pmax - own_min) < tol - margin:
                        keep = False
                    if not (height <= tol + margin or degenerate):
                        coplanar = False
                    if not (height <= tol - margin) or degenerate:
                        surely_coplanar = False
                if coplanar and length[ti] > 1e-9 * scale2:
                    coplanar = _inplane_may_overlap(p, n, ti, tj, scale2, tol - margin)
                if (keep and not surely_coplanar) or coplanar:
                    if count >= len(out_i):
                        return -1
                    out_i[count] = min(ti, tj)
                    out_j[count] = max(ti, tj)
                    out_shared[count] = shared
                    count += 1
        start = end
    return count


if numba is not None:
    _inplane_may_overlap = numba.njit(cache=True, nogil=True)(_inplane_may_overlap)
    survivors = numba.njit(cache=True, nogil=True)(_survivors)
else:
    survivors = None
