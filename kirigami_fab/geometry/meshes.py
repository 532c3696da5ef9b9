"""Small base meshes with extraordinary vertices.

Paper 3.1: a valence-n vertex of B opens to a 2n-gon hole; CB and C need even valences.
"""
from __future__ import annotations

import numpy as np

from ..mesh.quadmesh import QuadMesh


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
