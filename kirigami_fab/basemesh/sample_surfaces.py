"""Triangle test surfaces for the base-mesh generator (tests, benchmarks, examples).

Each is an irregular (jittered, diagonal-flipped) triangulation, so nothing is aligned with the
principal directions by construction. Sizes in mm.
"""
from __future__ import annotations

import numpy as np

from ..mesh.trisurface import TriSurface


def _grid_triangles(nu: int, nv: int, rng) -> np.ndarray:
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="xy")
    k = (j * (nu + 1) + i).ravel()
    a, b, c, d = k, k + 1, k + nu + 2, k + nu + 1
    flip = rng.random(len(k)) < 0.5
    t1 = np.where(flip[:, None], np.column_stack([a, b, c]), np.column_stack([a, b, d]))
    t2 = np.where(flip[:, None], np.column_stack([a, c, d]), np.column_stack([b, c, d]))
    return np.concatenate([t1, t2])


def _param_grid(nu, nv, rng, jitter):
    s, t = np.meshgrid(np.linspace(0, 1, nu + 1), np.linspace(0, 1, nv + 1), indexing="xy")
    s, t = s.ravel(), t.ravel()
    inner = (s > 0) & (s < 1) & (t > 0) & (t < 1)
    s = s + inner * jitter / nu * (rng.random(len(s)) - 0.5)
    t = t + inner * jitter / nv * (rng.random(len(t)) - 0.5)
    return s, t


def sphere_cap(radius: float = 100.0, opening_deg: float = 60.0, n: int = 40, seed: int = 0) -> TriSurface:
    """A spherical cap (half-angle ``opening_deg``): a square grid mapped to the disk (no pole)."""
    rng = np.random.default_rng(seed)
    s, t = _param_grid(n, n, rng, 0.35)
    # square domain mapped to the disk, then lifted to the sphere
    x, y = 2 * s - 1, 2 * t - 1
    dx, dy = x * np.sqrt(np.maximum(1 - y**2 / 2, 0)), y * np.sqrt(np.maximum(1 - x**2 / 2, 0))
    rho = np.hypot(dx, dy)
    ang = np.arctan2(dy, dx)
    phi = np.radians(opening_deg) * rho
    P = radius * np.column_stack([np.sin(phi) * np.cos(ang), np.sin(phi) * np.sin(ang), np.cos(phi)])
    return TriSurface(P, _grid_triangles(n, n, rng), name="sphere_cap", source="sample sphere_cap")


def torus_patch(R: float = 80.0, r: float = 35.0, n: int = 40, seed: int = 0,
                u_range=(0.0, 0.5 * np.pi), v_range=(-0.6 * np.pi, 0.6 * np.pi)) -> TriSurface:
    """A torus patch over both the outer (K > 0) and inner (K < 0) parts."""
    rng = np.random.default_rng(seed)
    s, t = _param_grid(n, n, rng, 0.35)
    u = u_range[0] + (u_range[1] - u_range[0]) * s
    v = v_range[0] + (v_range[1] - v_range[0]) * t
    P = np.column_stack([(R + r * np.cos(v)) * np.cos(u), (R + r * np.cos(v)) * np.sin(u), r * np.sin(v)])
    return TriSurface(P, _grid_triangles(n, n, rng), name="torus_patch", source="sample torus_patch")


def noisy_scan(size: float = 200.0, n: int = 50, noise: float = 0.003, seed: int = 0) -> TriSurface:
    """A scanned-like height field.

    A smooth saddle-and-bump shape plus normal noise of ``noise`` x size (default 0.3 % of
    the size, i.e. 0.6 mm on 200 mm).
    """
    rng = np.random.default_rng(seed)
    s, t = _param_grid(n, n, rng, 0.35)
    x, y = size * (s - 0.5), size * (t - 0.5)
    z = 0.12 * size * ((x / size) ** 2 * 2.0 - (y / size) ** 2 * 1.2) + 0.06 * size * np.sin(2.2 * x / size) * np.cos(1.7 * y / size)
    z = z + noise * size * rng.standard_normal(len(z))
    return TriSurface(np.column_stack([x, y, z]), _grid_triangles(n, n, rng), name="noisy_scan", source="sample noisy_scan")


def _icosahedron() -> tuple[np.ndarray, np.ndarray]:
    """The unit icosahedron: 12 vertices, 20 counter-clockwise faces."""
    g = (1.0 + np.sqrt(5.0)) / 2.0
    V = np.array([[-1, g, 0], [1, g, 0], [-1, -g, 0], [1, -g, 0], [0, -1, g], [0, 1, g],
                  [0, -1, -g], [0, 1, -g], [g, 0, -1], [g, 0, 1], [-g, 0, -1], [-g, 0, 1]], dtype=np.float64)
    F = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
                  [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8],
                  [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]], dtype=np.int64)
    return V / np.linalg.norm(V, axis=1, keepdims=True), F


def _subdivide(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One 1-to-4 split of every triangle at its edge midpoints (one midpoint per edge)."""
    corners = np.stack([F, np.roll(F, -1, axis=1)], axis=2)          # (m, 3, 2): edge k runs k -> k+1
    edges, edge_of = np.unique(np.sort(corners.reshape(-1, 2), axis=1), axis=0, return_inverse=True)
    mid = len(V) + edge_of.reshape(-1, 3)                             # midpoint of edge k of each face
    a, b, c = F.T
    ab, bc, ca = mid.T
    faces = np.concatenate([np.column_stack(t) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))])
    return np.concatenate([V, V[edges].mean(axis=1)]), faces


def icosphere(radius: float = 100.0, subdivisions: int = 3, jitter: float = 0.1, seed: int = 0) -> TriSurface:
    """A closed sphere (for cutting tests).

    A subdivided icosahedron whose vertices are moved along the sphere by up to ``jitter`` / 2 of the
    edge length (seeded), as the other samples are jittered.

    Why jittered: the exact icosphere is symmetric, so the most curved vertex (the cut's seed), the
    field's singularities and the cuts are ties that round-off breaks, and round-off differs with
    the CPU (the BLAS kernel picked at run time): the base mesh was a different one on each machine.
    Built here, not by a mesh library, so that the sample stays the same across library versions.
    """
    rng = np.random.default_rng(seed)
    V, F = _icosahedron()
    for _ in range(int(subdivisions)):
        V, F = _subdivide(V, F)
        V /= np.linalg.norm(V, axis=1, keepdims=True)
    edge = np.linalg.norm(V[F[:, 0]] - V[F[:, 1]], axis=1).mean()
    step = jitter * edge * (rng.random((len(V), 3)) - 0.5)
    step -= (step * V).sum(axis=1, keepdims=True) * V                 # tangential
    V = V + step
    V = radius * V / np.linalg.norm(V, axis=1, keepdims=True)
    return TriSurface(V, F, name="sphere", source="sample icosphere")


def closed_torus(R: float = 80.0, r: float = 30.0, n: int = 48, m: int = 24) -> TriSurface:
    """A closed torus (genus 1) triangulated on its (u, v) grid."""
    u, v = np.meshgrid(np.arange(n) * 2 * np.pi / n, np.arange(m) * 2 * np.pi / m, indexing="xy")
    u, v = u.ravel(), v.ravel()
    P = np.column_stack([(R + r * np.cos(v)) * np.cos(u), (R + r * np.cos(v)) * np.sin(u), r * np.sin(v)])
    i, j = np.meshgrid(np.arange(n), np.arange(m), indexing="xy")
    a = (j * n + i).ravel()
    b = (j * n + (i + 1) % n).ravel()
    c = (((j + 1) % m) * n + (i + 1) % n).ravel()
    d = (((j + 1) % m) * n + i).ravel()
    F = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    return TriSurface(P, F, name="torus", source="sample closed_torus")


def torus_band(R: float = 80.0, r: float = 30.0, half_angle_deg: float = 50.0, n: int = 64, m: int = 16) -> TriSurface:
    """The outer band of a torus (|v| <= half_angle, K > 0).

    An annulus, closed around the axis, so it must be cut once to unfold (a seam that M closes
    again).
    """
    a = np.radians(half_angle_deg)
    u, v = np.meshgrid(np.arange(n) * 2 * np.pi / n, np.linspace(-a, a, m + 1), indexing="xy")
    u, v = u.ravel(), v.ravel()
    P = np.column_stack([(R + r * np.cos(v)) * np.cos(u), (R + r * np.cos(v)) * np.sin(u), r * np.sin(v)])
    i, j = np.meshgrid(np.arange(n), np.arange(m), indexing="xy")
    a0 = (j * n + i).ravel()
    b0 = (j * n + (i + 1) % n).ravel()
    c0 = ((j + 1) * n + (i + 1) % n).ravel()
    d0 = ((j + 1) * n + i).ravel()
    F = np.concatenate([np.column_stack([a0, b0, c0]), np.column_stack([a0, c0, d0])])
    return TriSurface(P, F, name="torus_band", source="sample torus_band")


def torus_misalignment(mesh) -> np.ndarray:
    """(m,) degrees between a torus quad mesh's face midlines and the torus's principal directions.

    The torus is about the z axis; its exact principal directions are its parallels and meridians.
    The angle is 0 for a principal net.
    """
    from .quality import midlines

    V, F = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    mu, mv = midlines(V, F)
    c = V[F].mean(axis=1)
    par = np.column_stack([-c[:, 1], c[:, 0], np.zeros(len(c))])
    par /= np.linalg.norm(par, axis=1, keepdims=True)

    def angle(m):
        m = m / np.linalg.norm(m, axis=1, keepdims=True)
        a = np.degrees(np.arccos(np.clip(np.abs((m * par).sum(1)), 0, 1)))
        return np.minimum(a, 90 - a)

    return np.maximum(angle(mu), angle(mv))
