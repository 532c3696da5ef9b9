"""What kinds need of their base mesh.

A principal curvature net (C, support structures), one sheet around every inner vertex (star
umbilics of valence >= 6 need cuts in C).
"""
from __future__ import annotations

import warnings

import numpy as np

from ..errors import DesignError
from ..mesh.combinatorics import straight_line, vertex_ring
from ..mesh.quadmesh import QuadMesh
from ..basemesh.quality import angle_deviation, planarity

#: beyond these a base mesh is reported as far from a principal net (docs/decisions.md, principal nets)
PRINCIPAL_ANGLE_DEG = 5.0       # orthogonality: deviation of the midline angle from 90 degrees
PRINCIPAL_PLANARITY = 2e-2      # conjugacy: diagonal distance / mean edge length


class KindWarning(UserWarning):
    """A design is poorly suited to the kirigami kind asked for (the solve still runs)."""


def umbilic_vertices(base: QuadMesh) -> np.ndarray:
    """Inner vertices of valence >= 6 (star umbilics of a principal net)."""
    return np.flatnonzero(~np.asarray(base.boundary_vertices) & (np.asarray(base.valence) >= 6))


def umbilic_cuts(base: QuadMesh, cuts=None) -> list[np.ndarray]:
    """Cuts that let a C kirigami unfold at its star umbilics.

    From every inner vertex of valence >= 6 that no given cut touches, every other straight mesh
    line (3 at valence 6; of the two such sets, the one that reaches the boundary or a cut in
    fewer edges). A line may end on another umbilic, which gets its own lines. Vertex indices are
    those of ``base``.
    """
    valence = np.asarray(base.valence)
    given = set(int(v) for line in (cuts or []) for v in line)
    on_cut = set(given)
    out: list[np.ndarray] = []
    for v in umbilic_vertices(base):
        if int(v) in given:
            continue
        ring = vertex_ring(base, int(v))
        best = None
        for first in (0, 1):
            lines = [straight_line(base, int(v), int(w), on_cut - {int(v)}) for w in ring[first::2]]
            if all(end in ("boundary", "stop", "irregular") for _, end in lines):
                length = sum(len(line) for line, _ in lines)
                if best is None or length < best[0]:
                    best = (length, [line for line, _ in lines])
        if best is None:
            raise DesignError(f"{base.source}: vertex {int(v)}: a C kirigami does not unfold as one sheet at a "
                              f"valence-{int(valence[v])} vertex, and neither set of every other mesh line from it "
                              "reaches the boundary; give cuts from it to the boundary (--cut)")
        out.extend(best[1])
        on_cut.update(int(u) for line in best[1] for u in line)
    return out


def principal_net_measure(base: QuadMesh) -> dict:
    """How far the base mesh is from a principal net: orthogonality (deg) and conjugacy (planarity).

    The orthogonality criterion leaves out the faces at inner vertices of valence n != 4: a
    principal net has corner angles of about 2 pi / n there, so the midlines of those faces are
    off 90 degrees by a fixed amount however fine the net (docs/decisions.md, principal nets).
    ``angle_dev_max_deg`` still reports every face,
    ``angle_dev_regular_max_deg`` the faces the criterion uses.
    """
    V, F = np.asarray(base.vertices), np.asarray(base.faces)
    angle = angle_deviation(V, F)
    plan = planarity(V, F) / base.mean_edge_length
    irregular = (np.asarray(base.valence) != 4) & ~np.asarray(base.boundary_vertices)
    regular = ~irregular[F].any(axis=1)
    angle_regular = float(angle[regular].max()) if regular.any() else float(angle.max())
    return {"angle_dev_max_deg": float(angle.max()), "angle_dev_mean_deg": float(angle.mean()),
            "angle_dev_regular_max_deg": angle_regular,
            "planarity_max": float(plan.max()), "planarity_avg": float(plan.mean()),
            "principal": bool(angle_regular <= PRINCIPAL_ANGLE_DEG and plan.max() <= PRINCIPAL_PLANARITY)}


def check_principal(base: QuadMesh, kind: str) -> dict:
    """:func:`principal_net_measure`, with a :class:`KindWarning` when ``base`` is far from a principal net."""
    measure = principal_net_measure(base)
    if not measure["principal"]:
        warnings.warn(f"{base.source}: {kind} kirigami needs a principal curvature net, and this base mesh is far "
                      f"from one (orthogonality off by up to {measure['angle_dev_regular_max_deg']:.1f} deg, planarity up to "
                      f"{measure['planarity_max']:.1e} of the edge length); expect a poor or no convergence -- remesh it "
                      "with `kirigami-fab base INPUT --field principal --out B.obj`",
                      KindWarning, stacklevel=3)
    return measure


def faces_off_principal(base: QuadMesh) -> np.ndarray:
    """Indices of the base faces beyond the principal-net thresholds (orthogonality or planarity)."""
    V, F = np.asarray(base.vertices), np.asarray(base.faces)
    return np.flatnonzero((angle_deviation(V, F) > PRINCIPAL_ANGLE_DEG)
                          | (planarity(V, F) / base.mean_edge_length > PRINCIPAL_PLANARITY))
