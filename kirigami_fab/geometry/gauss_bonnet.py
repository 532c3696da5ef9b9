"""Discrete Gauss-Bonnet on kirigami (paper 3.4, Fig. 10).

Angle defect of a vertex p of a polyhedral surface: 2 pi minus the angle sum at p (interior),
pi minus it on the boundary (Cohen-Steiner and Morvan); sum of defects = 2 pi chi.

Two statements are checked on solved kirigami:

1. *Every closing class*: a vertex P of M (the copies of one point, merged by the closing pairs)
   has the defect 2 pi - (angles of the faces of M at P). In M-bar the same faces sit around the
   copies c of P, each on the rim of a hole with the hole's interior angle h(c) = 2 pi - (face
   angles at c), so the signed *gap* of P in M-bar is sum_c h(c) - 2 pi (|P| - 1). Gap (from
   M-bar alone) = defect (from M alone) to the precision of the isometry.
2. *Seamless box tops* (support structures, Fig. 10): around a vertex of the top mesh T the
   copies of each top edge in the two top faces at it are rotated by the gap angle omega
   (positive when the gap opens away from the vertex, counter-clockwise order of M-bar);
   sum omega = 2 pi - (top angles at the vertex) = defect of T in M; over a patch, the sum of
   the gaps is the total curvature of T, 2 pi chi minus the boundary turning (exact).
"""
from __future__ import annotations

import numpy as np

from ..errors import DesignError
from ..kinds import all_kinds, get_kind
from ..topology.boxes import uncut_mesh
from ..topology.model import TOP


def corner_angles(points: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(F, 4) interior angle of every face corner (0 at a collapsed corner)."""
    p = np.asarray(points)[faces]
    a = np.roll(p, -1, axis=1) - p
    b = np.roll(p, 1, axis=1) - p
    na, nb = np.linalg.norm(a, axis=2), np.linalg.norm(b, axis=2)
    ok = (na > 0) & (nb > 0)
    if p.shape[2] == 2:
        cross = np.abs(a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0])
    else:
        cross = np.linalg.norm(np.cross(a, b), axis=2)
    dot = np.einsum("fkd,fkd->fk", a, b)
    return np.where(ok, np.arctan2(cross, dot), 0.0)


def class_defects(result) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(classes, defect in M, gap in M-bar) of the closing classes inside the sheet.

    A class counts when its copies all lie inside the sheet or on holes (not on its outline) and
    are all corners of faces.
    """
    t = result.topology
    classes = t.closing_classes
    n = int(classes.max()) + 1
    angle_M = corner_angles(result.M, t.faces)
    angle_bar = corner_angles(result.Mbar, t.faces)
    # a collapsed face (pyramid top) has no corner angles; only count distinct corners
    first = np.ones_like(t.faces, dtype=bool)
    for k in range(1, 4):
        first[:, k] = ~(t.faces[:, [k]] == t.faces[:, :k]).any(axis=1)
    sum_M = np.bincount(classes[t.faces[first]], angle_M[first], minlength=n)
    per_copy_bar = np.bincount(t.faces[first], angle_bar[first], minlength=t.n_vertices)
    sum_bar = np.bincount(classes, per_copy_bar, minlength=n)
    on_outline = np.zeros(t.n_vertices, dtype=bool)
    for loop in t.outlines:
        on_outline[loop] = True
    bad = np.bincount(classes, on_outline.astype(float), minlength=n) > 0
    keep = np.flatnonzero(~bad & (np.bincount(classes[t.faces.ravel()], minlength=n) > 0))
    copies = np.bincount(classes, minlength=n)
    defect_M = 2 * np.pi - sum_M
    # gap from M-bar: sum over copies of the hole angle 2 pi - face angles, minus 2 pi (|P| - 1)
    gap = 2 * np.pi * copies - sum_bar - 2 * np.pi * (copies - 1)
    return keep, defect_M[keep], gap[keep]


def top_mesh(result) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (n_base, 3), faces) of the mesh T of box tops in M.

    For kinds whose top corners over a base vertex coincide (support, gsupport, C). Faces of T
    are the box tops.
    """
    t = result.topology
    tops = np.flatnonzero(t.top_face >= 0)
    over = result.base.faces[t.top_face[tops], t.top_corner[tops]]
    T = np.full((t.n_base_vertices, 3), np.nan)
    T[over] = result.M[tops]
    faces = result.base.faces[t.face_base[t.face_kind == TOP]]
    return T, faces


def top_gap_angles(result) -> tuple[np.ndarray, np.ndarray]:
    """Gap angles at the interior base vertices of a kirigami with seamless tops (all base faces carry boxes).

    Returns (vertices, sum of omega per vertex), from M-bar alone.
    """
    t = result.topology
    base = result.base
    if len(t.box_faces) != base.n_faces:
        raise ValueError("gap angles of seamless tops need a box on every base face")
    top_of_face = np.empty((base.n_faces, 4), dtype=np.int64)
    top_of_face[t.face_base[t.face_kind == TOP]] = t.faces[t.face_kind == TOP]
    ef = base.edge_faces
    inner = np.flatnonzero((ef >= 0).all(axis=1))
    a, b = base.edges[inner, 0], base.edges[inner, 1]
    f, g = ef[inner, 0], ef[inner, 1]                 # f runs a -> b, g runs b -> a

    def corner(face, v):
        return np.argmax(base.faces[face] == v[:, None], axis=1)

    Mbar = result.Mbar
    omega_sum = np.zeros(base.n_vertices)
    for start, end in ((a, b), (b, a)):
        # the face in which the edge runs start -> end comes counter-clockwise after the other one
        f_after = np.where(start == a, f, g)
        f_before = np.where(start == a, g, f)
        d_after = Mbar[top_of_face[f_after, corner(f_after, end)]] - Mbar[top_of_face[f_after, corner(f_after, start)]]
        d_before = Mbar[top_of_face[f_before, corner(f_before, end)]] - Mbar[top_of_face[f_before, corner(f_before, start)]]
        cross = d_before[:, 0] * d_after[:, 1] - d_before[:, 1] * d_after[:, 0]
        omega = np.arctan2(cross, np.einsum("ij,ij->i", d_before, d_after))
        np.add.at(omega_sum, start, omega)
    interior = np.flatnonzero(~base.boundary_vertices)
    return interior, omega_sum[interior]


def mesh_defects(vertices: np.ndarray, faces: np.ndarray, boundary: np.ndarray) -> np.ndarray:
    """(n,) angle defect of every vertex: 2 pi - sum (interior), pi - sum (boundary)."""
    angles = corner_angles(vertices, faces)
    total = np.bincount(faces.ravel(), angles.ravel(), minlength=len(vertices))
    return np.where(boundary, np.pi, 2 * np.pi) - total


def hole_angle_excess(result) -> np.ndarray:
    """(n,) for every inner vertex v of the uncut base mesh (NaN on its boundary).

    The angle the faces of M carry at and over v minus the angle a one-sheet unfolding has there,
    (h + 2) pi for the h corners of the h-gon hole that v opens to (h = valence for CB and C,
    twice it for B).

    Zero (to the isometry's precision) wherever M-bar is one sheet around v; a cut through v
    releases it, and a positive excess (more angle than the plane has) needs v split in M-bar --
    a slit ending at v would make the sheet overlap itself there.
    """
    t = result.topology
    per_hole_corner = get_kind(t.kind).hole_corners
    if per_hole_corner is None:
        defined = ", ".join(spec.name for spec in all_kinds() if spec.hole_corners is not None)
        raise DesignError(f"the hole angle excess is defined for {defined} kirigami, not {t.kind}")
    cut_origin = t.options.get("cut_origin")
    origin = np.arange(result.base.n_vertices) if cut_origin is None else np.asarray(cut_origin)
    owner = origin[t.standing_vertex(result.base.faces)]     # of the uncut mesh
    uncut = uncut_mesh(result.base, None if cut_origin is None else origin)
    total = np.bincount(owner[t.faces].ravel(), corner_angles(result.M, t.faces).ravel(),
                        minlength=uncut.n_vertices)
    excess = total - (per_hole_corner * np.asarray(uncut.valence) + 2) * np.pi
    return np.where(np.asarray(uncut.boundary_vertices), np.nan, excess)
