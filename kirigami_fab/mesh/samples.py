"""Sample meshes for the tests, the benchmarks and examples: one catalogue. Sizes in mm.

- quad base meshes: :func:`flat_grid`, :func:`fan_mesh` (n quads around one extraordinary vertex),
  :func:`star_mesh` (n sectors of k x k quads; paper 3.1: a valence-n vertex of B opens to a
  2n-gon hole, CB and C need even valences) and :func:`principal_star_mesh` (a true principal
  net around a valence-6 vertex), the last two with their smooth references;
- triangle surfaces for the base-mesh generator: :func:`sphere_cap`, :func:`torus_patch`,
  :func:`noisy_scan`, :func:`icosphere`, :func:`closed_torus`, :func:`torus_band`. Each is an
  irregular (jittered, diagonal-flipped) triangulation, so nothing is aligned with the principal
  directions by construction.
"""
from __future__ import annotations

import numpy as np

from .quadmesh import QuadMesh
from .trisurface import TriSurface


# ---- quad base meshes ------------------------------------------------------------------------------
def flat_grid(nu: int, nv: int, edge: float = 20.0) -> QuadMesh:
    """A flat (nu x nv)-face square grid in the xy-plane, faces counter-clockwise."""
    x, y = np.meshgrid(np.arange(nu + 1) * edge, np.arange(nv + 1) * edge, indexing="xy")
    vertices = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="xy")
    k = (j * (nu + 1) + i).ravel()
    faces = np.column_stack([k, k + 1, k + nu + 2, k + nu + 1])
    return QuadMesh(vertices, faces, grid_shape=(nv + 1, nu + 1), name="flat", source="flat grid")


def fan_mesh(n: int, radius: float = 30.0, bend: float = 0.002) -> QuadMesh:
    """Quads, n of them, around a centre vertex of valence n (an extraordinary vertex), gently curved."""
    angles = np.arange(n) * 2 * np.pi / n
    mids = np.column_stack([radius * np.cos(angles), radius * np.sin(angles)])
    corners = 1.5 * radius * np.column_stack([np.cos(angles + np.pi / n), np.sin(angles + np.pi / n)])
    xy = np.concatenate([[[0.0, 0.0]], mids, corners])
    z = bend * (xy[:, 0] ** 2 - 0.5 * xy[:, 1] ** 2)
    k = np.arange(n)
    faces = np.column_stack([np.zeros(n, int), 1 + k, 1 + n + k, 1 + (k + 1) % n])
    return QuadMesh(np.column_stack([xy, z]), faces, name=f"fan{n}", source=f"fan{n}")


def star_mesh(n: int, k: int = 3, radius: float = 60.0, bend: float = 0.002) -> QuadMesh:
    """Quad sectors, n of them, around a centre vertex of valence n, each split into k x k quads.

    On the dome z = bend (x^2 + y^2). Every other vertex is regular (valence 4 inside). Its smooth
    reference surface is :func:`star_reference`.
    """
    xy, faces = _star_grid(n, k, radius)
    z = bend * (xy[:, 0] ** 2 + xy[:, 1] ** 2)
    return QuadMesh(np.column_stack([xy, z]), faces, name=f"star{n}", source=f"star mesh (valence {n})")


def star_reference(n: int, k: int = 3, radius: float = 60.0, bend: float = 0.002, *, refine: int = 6,
                   margin: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """(vertices, triangles): the dome of :func:`star_mesh` finely triangulated.

    Extended ``margin`` past the patch (like the built-in surfaces' references), so Pr-Err measures
    the distance to the smooth surface and boundary vertices that slide outwards stay over it.
    """
    xy, quads = _star_grid(n, k * refine, radius * (1 + margin))
    z = bend * (xy[:, 0] ** 2 + xy[:, 1] ** 2)
    return np.column_stack([xy, z]), np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])


def _star_grid(n: int, k: int, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """(xy (v, 2), faces (n k^2, 4)) of the planar star: n sectors of k x k quads around the origin."""
    if n < 3 or k < 1:
        raise ValueError("a star mesh needs n >= 3 sectors of k >= 1 quads a side")
    angles = 2 * np.pi * np.arange(n) / n
    mids = radius * np.column_stack([np.cos(angles), np.sin(angles)])
    corner_r = radius / np.cos(np.pi / n) if n > 3 else 1.2 * radius
    corners = corner_r * np.column_stack([np.cos(angles + np.pi / n), np.sin(angles + np.pi / n)])
    s = np.linspace(0.0, 1.0, k + 1)
    S, T = np.meshgrid(s, s, indexing="xy")              # S along spoke s, T along spoke s+1
    points, faces = [], []
    offset = 0
    for sector in range(n):
        O = np.zeros(2)
        A, C, Bm = mids[sector], corners[sector], mids[(sector + 1) % n]
        P = ((1 - S) * (1 - T))[..., None] * O + (S * (1 - T))[..., None] * A + (S * T)[..., None] * C \
            + ((1 - S) * T)[..., None] * Bm
        points.append(P.reshape(-1, 2))
        i, j = np.meshgrid(np.arange(k), np.arange(k), indexing="xy")
        q = (j * (k + 1) + i).ravel() + offset
        faces.append(np.column_stack([q, q + 1, q + k + 2, q + k + 1]))
        offset += (k + 1) ** 2
    points = np.concatenate(points)
    faces = np.concatenate(faces)
    # merge the copies of the points on the spokes (shared by neighbouring sectors)
    key = np.round(points / (1e-9 * radius)).astype(np.int64)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    xy = points[first[order]]
    return xy, rank[inverse.reshape(-1)][faces]


# ---- a true principal net around a valence-6 vertex ------------------------------------------------
#: sectors of the w-plane (quadrants, w = z^(3/2)) around the umbilic of the Enneper surface g = z^2
PRINCIPAL_STAR_SECTORS = 6


def principal_star_mesh(k: int = 3, reach: float = 0.5, size: float = 60.0) -> QuadMesh:
    """A principal curvature net with one valence-6 vertex.

    The generalised Enneper surface of Weierstrass data f = 1, g = z^2 around its umbilic z =
    0 (a monkey saddle there).

    Its Hopf differential is f g' dz^2 = 2 z dz^2, so the curvature lines are the lines
    Re w = const and Im w = const of w = z^(3/2) (dw^2 = (9/4) z dz^2 is real exactly along them).
    Once around z = 0 is 3 pi around w = 0: six quadrant grids of k x k quads, sector s being
    e^(i s pi / 2) (a + i b) with a, b = (i / k) reach^(3/2), i = 0..k, glued along their spokes
    and mapped by z = w^(2/3). The centre has valence 6, every other inner vertex valence 4.
    ``reach`` is |z| at the spoke ends (the sector corners reach 2^(1/3) of it), ``size`` the
    distance in space of the spoke ends from the centre.
    Its smooth reference surface is :func:`principal_star_reference`.
    """
    if k < 1 or not (0.0 < reach <= 1.0) or not size > 0:
        raise ValueError("a principal star needs k >= 1 quads a side, 0 < reach <= 1 and size > 0")
    t = np.linspace(0.0, reach ** 1.5, k + 1)
    z, faces = _principal_star_grid(t)
    X = enneper_z2(z)
    scale = size / np.linalg.norm(enneper_z2(np.array([reach])))
    return QuadMesh(scale * X, faces, name="principal_star6",
                    source=f"principal star mesh (Enneper g = z^2, valence 6, k = {k})")


def principal_star_reference(k: int = 3, reach: float = 0.5, size: float = 60.0, *,
                             refine: int = 6, margin: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """(vertices, triangles): the surface of :func:`principal_star_mesh` finely triangulated.

    The same curvature-line grid, ``refine`` times denser, extended ``margin`` past the patch in |z|.
    """
    t = np.linspace(0.0, (reach * (1 + margin)) ** 1.5, k * refine + 1)
    z, quads = _principal_star_grid(t)
    scale = size / np.linalg.norm(enneper_z2(np.array([reach])))
    return scale * enneper_z2(z), np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])


def enneper_z2(z: np.ndarray) -> np.ndarray:
    """(n, 3) X(z) = Re int (f (1 - g^2) / 2, i f (1 + g^2) / 2, f g) dz for f = 1, g = z^2, X(0) = 0."""
    z = np.asarray(z, dtype=np.complex128)
    z3, z5 = z ** 3, z ** 5
    return np.column_stack([(0.5 * (z - z5 / 5)).real, (0.5j * (z + z5 / 5)).real, (z3 / 3).real])


def _principal_star_grid(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(z (v,) complex, faces (6 k^2, 4)).

    The six quadrant grids t x t of the w-plane, glued along their spokes and mapped to z = w^(2/3)
    on the sheet 0 <= arg w < 3 pi.
    """
    n, k = PRINCIPAL_STAR_SECTORS, len(t) - 1
    # numbering: centre 0; spoke s (the a-axis of sector s, angle s pi / 2 in w), points 1..k;
    # then the k x k inner points of every sector. Sector s's b-axis is sector s + 1's a-axis.
    s, j, i = np.meshgrid(np.arange(n), np.arange(k + 1), np.arange(k + 1), indexing="ij")
    spoke = lambda sector, r: 1 + sector * k + (r - 1)             # noqa: E731
    inner = 1 + n * k + (s * k + (j - 1)) * k + (i - 1)
    ids = np.where((i == 0) & (j == 0), 0,
                   np.where(j == 0, spoke(s, i), np.where(i == 0, spoke((s + 1) % n, j), inner)))
    w = np.exp(0.5j * np.pi * s) * (t[i] + 1j * t[j])            # on the Riemann surface: keep arg in [0, 3 pi)
    arg = 0.5 * np.pi * s + np.arctan2(t[j], t[i])
    z_all = np.abs(w) ** (2 / 3) * np.exp(2j / 3 * arg)
    z = np.zeros(1 + n * k + n * k * k, dtype=np.complex128)
    z[ids.ravel()] = z_all.ravel()
    # (i, j) (i, j+1) (i+1, j+1) (i+1, j): clockwise in w and z, so that with X(z) (whose xy
    # projection is the mirror image of z / 2 near 0) the face normals point to +z
    q = ids[:, :-1, :-1], ids[:, 1:, :-1], ids[:, 1:, 1:], ids[:, :-1, 1:]
    return z, np.stack([a.ravel() for a in q], axis=1)


# ---- triangle surfaces ----------------------------------------------------------------------------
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
