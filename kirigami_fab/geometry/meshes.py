"""Small base meshes with extraordinary vertices (paper 3.1: a valence-n vertex of B opens to a
2n-gon hole; CB and C need even valences)."""
from __future__ import annotations

import numpy as np

from ..mesh.quadmesh import QuadMesh


def star_mesh(n: int, k: int = 3, radius: float = 60.0, bend: float = 0.002) -> QuadMesh:
    """n quad sectors around a centre vertex of valence n, each split into k x k quads, on the dome
    z = bend (x^2 + y^2). Every other vertex is regular (valence 4 inside). Its smooth reference
    surface is :func:`star_reference`."""
    xy, faces = _star_grid(n, k, radius)
    z = bend * (xy[:, 0] ** 2 + xy[:, 1] ** 2)
    return QuadMesh(np.column_stack([xy, z]), faces, name=f"star{n}", source=f"star mesh (valence {n})")


def star_reference(n: int, k: int = 3, radius: float = 60.0, bend: float = 0.002, *, refine: int = 6,
                   margin: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """(vertices, triangles): the dome of :func:`star_mesh` finely triangulated, extended ``margin``
    past the patch (like the built-in surfaces' references), so Pr-Err measures the distance to
    the smooth surface and boundary vertices that slide outwards stay over it."""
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
