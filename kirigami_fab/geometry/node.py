"""A CB node as a spherical 4-bar linkage (paper 3.2, Fig. 5).

Around an interior valence-4 vertex v of a CB kirigami the closed node consists of four rigid
bodies -- two boxes and two flat quads, alternating -- hinged along the four base edges at v.
All hinge lines pass through v, so the bodies move as a spherical 4-bar with one degree of
freedom: fix body 0, turn body 1 about hinge 0 by phi; body 3 turns about hinge 3 by the psi
that keeps the angle between hinges 1 and 2 (body 2 rigid); body 2 follows. Every closing pair
of the node stays closed along the whole motion (the hole stays shut), every body stays rigid,
and the motion ends where the two branches of psi meet (the linkage's dead point).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..topology.model import TOP


def rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * (K @ K)


@dataclass(frozen=True, eq=False)
class CBNode:
    centre: np.ndarray          # (3,) v in M
    axes: np.ndarray            # (4, 3) unit hinge directions E_0..E_3; body k lies between E_{k-1} and E_k
    bodies: tuple               # 4 arrays of M-vertex indices, body 0 (fixed), 1, 2, 3
    base_faces: np.ndarray      # (4,) base face of every body
    M: np.ndarray               # (V, 3) the kirigami's folded positions

    @property
    def link_angles(self) -> np.ndarray:
        """(4,) the fixed angle of every body between its two hinges."""
        a = self.axes
        return np.arccos(np.clip(np.einsum("ij,ij->i", np.roll(a, 1, axis=0), a), -1, 1))

    def _psi(self, phi: float):
        """Both solutions psi of the loop closure for input phi (None where the linkage cannot reach)."""
        E0, E1, E2, E3 = self.axes
        e1 = rotation(E0, phi) @ E1
        c = np.dot(E2, E3) * E3
        p = E2 - c
        q = np.cross(E3, E2)
        target = np.dot(E1, E2)                # body 2 keeps the angle between its hinges
        A, B, C = np.dot(p, e1), np.dot(q, e1), target - np.dot(c, e1)
        radius = np.hypot(A, B)
        if radius == 0 or abs(C) > radius:
            return None
        base, spread = np.arctan2(B, A), np.arccos(np.clip(C / radius, -1, 1))
        return base - spread, base + spread, float(radius - abs(C))

    def configuration(self, phi: float, branch: int | None = None) -> np.ndarray:
        """(V, 3) positions of the node's vertices for input angle phi (others as in M).

        The branch that continues the folded state (psi = 0 at phi = 0) unless ``branch`` is 0 or
        1.
        """
        sol = self._psi(phi)
        if sol is None:
            raise ValueError(f"phi = {phi:.4f} is outside the linkage's range")
        psi_options = sol[:2]
        if branch is None:
            reference = self._psi(0.0)[:2]
            branch = int(np.argmin([abs(np.angle(np.exp(1j * r))) for r in reference]))
        psi = psi_options[branch]
        E0, E1, E2, E3 = self.axes
        R1 = rotation(E0, phi)
        R3 = rotation(E3, psi)
        e1, e2 = R1 @ E1, R3 @ E2
        R2 = _frame_map(E1, E2, e1, e2)
        out = np.array(self.M)
        for body, R in zip(self.bodies, (np.eye(3), R1, R2, R3), strict=False):
            out[body] = self.centre + (self.M[body] - self.centre) @ R.T
        return out

    def reach(self, steps: int = 2000, limit: float = np.pi) -> tuple[float, float]:
        """(phi_min, phi_max): the connected range of input angles around 0 the linkage reaches."""
        grid = np.linspace(0, limit, steps)
        ends = []
        for sign in (-1.0, 1.0):
            last = 0.0
            for phi in grid[1:]:
                if self._psi(sign * phi) is None:
                    break
                last = sign * phi
            ends.append(last)
        return ends[0], ends[1]

    def slack(self, phi: float) -> float:
        """Distance of the closure equation from its dead point (0 where the two branches meet)."""
        sol = self._psi(phi)
        return -1.0 if sol is None else sol[2]


def _frame_map(a0, b0, a1, b1) -> np.ndarray:
    """The rotation taking unit vectors (a0, b0) to (a1, b1) (equal angles)."""
    def frame(a, b):
        x = a / np.linalg.norm(a)
        z = np.cross(a, b)
        z /= np.linalg.norm(z)
        return np.column_stack([x, np.cross(z, x), z])
    return frame(a1, b1) @ frame(a0, b0).T


def cb_node(result, base_vertex: int) -> CBNode:
    """The node of a CB (or C) kirigami around an interior valence-4 base vertex."""
    base, t = result.base, result.topology
    if base.boundary_vertices[base_vertex] or base.valence[base_vertex] != 4:
        raise ValueError(f"base vertex {base_vertex} is not an interior vertex of valence 4")
    faces = base.faces
    incident = np.flatnonzero((faces == base_vertex).any(axis=1))
    order, ends = [int(incident[0])], []
    for _ in range(4):
        f = order[-1]
        c = int(np.flatnonzero(faces[f] == base_vertex)[0])
        n = int(faces[f, (c + 1) % 4])
        ends.append(n)
        across = [g for g in incident if g != f and n in faces[g]]
        order.append(int(across[0]))
    order = order[:4]
    v_copy = int(np.flatnonzero(t.base_vertex == base_vertex)[0])
    centre = result.M[v_copy]
    rep = t.base_vertex_class
    axes = np.array([result.M[rep[n]] - centre for n in ends])
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    # body k lies between hinges E_{k-1} and E_k: the face F_k sits between edges ends[k-1] and ends[k]
    bodies = []
    for f in order:
        members = np.unique(t.faces[t.face_base == f])
        bodies.append(members)
    # F_k is followed by F_{k+1} across E_k; rotate the labels so body k spans E_{k-1}, E_k
    return CBNode(centre=centre, axes=axes, bodies=tuple(bodies), base_faces=np.array(order), M=np.asarray(result.M))


def node_closing_error(node: CBNode, positions: np.ndarray, result) -> float:
    """Largest distance between two vertices of the node that coincide in M (closing classes)."""
    cls = result.topology.closing_classes
    members = np.concatenate(node.bodies)
    worst = 0.0
    for c in np.unique(cls[members]):
        same = members[cls[members] == c]
        if len(same) > 1:
            p = positions[same]
            worst = max(worst, float(np.linalg.norm(p - p[0], axis=1).max()))
    return worst


def is_box(result, base_face: int) -> bool:
    t = result.topology
    return bool(((t.face_base == base_face) & (t.face_kind == TOP)).any())
