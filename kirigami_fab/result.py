"""The solver's result: M, M-bar, the base meshes, metrics and the verdict."""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ._arrays import frozen_array
from .mesh.quadmesh import QuadMesh
from .topology.model import KirigamiTopology
from .vectors import quad_normals, unit


@dataclass(frozen=True)
class Metrics:
    """A-posteriori error measures (paper Fig. 17), all relative (dimensionless)."""

    l_err: float             # ||L_bar - L|| / ||L|| over the edges of M
    planarity_max: float     # distance between the diagonals / mean edge length
    planarity_avg: float
    surface_err_max: float   # base vertices' distance to the reference / its (principal-axes) bbox diagonal
    surface_err_avg: float
    closure_max: float       # max closing-pair distance / mean edge length
    flipped_faces: int       # faces of M-bar with non-positive orientation
    overlapping_pairs: int   # pairs of M-bar faces whose interiors overlap
    box_height_min: float    # smallest box height / mean edge length
    box_height_max: float
    colliding_pairs: int = 0         # pairs of faces of the folded M that intersect (not neighbours)
    collision_depth_max: float = 0.0  # deepest penetration of such a pair / mean edge length

    def as_dict(self) -> dict:
        return {k: (float(v) if isinstance(v, float) else int(v)) for k, v in self.__dict__.items()}


@dataclass(frozen=True, eq=False)
class KirigamiResult:
    """A solved (or attempted) kirigami.

    M           (V, 3) folded positions (closing pairs coincide)
    Mbar        (V, 2) the unfolding in the plane z = 0, faces counter-clockwise
    base        the input base mesh B (reference)
    B, Bbar     optimised base mesh (n_b, 3) and its correspondence in the plane (n_b, 2)
    """

    topology: KirigamiTopology
    base: QuadMesh
    M: np.ndarray
    Mbar: np.ndarray
    B: np.ndarray
    Bbar: np.ndarray
    metrics: Metrics
    converged: bool
    failed: tuple[str, ...]
    iterations: int
    seconds: float
    parameters: dict = field(default_factory=dict)
    history: tuple[float, ...] = ()
    face_planarity: np.ndarray | None = None

    def __post_init__(self):
        for name in ("M", "Mbar", "B", "Bbar"):
            object.__setattr__(self, name, frozen_array(getattr(self, name), dtype=np.float64))
        if self.face_planarity is not None:
            object.__setattr__(self, "face_planarity", frozen_array(self.face_planarity))

    @property
    def faces(self) -> np.ndarray:
        return self.topology.faces

    @property
    def kind(self) -> str:
        return self.topology.kind

    @property
    def timings(self) -> dict:
        """Wall-clock seconds per solve phase (solver.timings), with "other" and "total"."""
        return dict(self.parameters.get("timings", {}))

    @cached_property
    def Mbar3(self) -> np.ndarray:
        """(V, 3) M-bar with z = 0."""
        return frozen_array(np.column_stack([self.Mbar, np.zeros(len(self.Mbar))]))

    @cached_property
    def fold_angles(self) -> np.ndarray:
        """(E,) signed fold angle in radians of every M-bar edge (0 on cut edges).

        For the edge a->b of face f1 (f2 on the other side), with normals n1, n2 of the folded
        faces in M and e the unit edge direction in M: angle = atan2((n1 x n2).e, n1.n2).
        Positive is a mountain fold, negative a valley fold, seen from the +z side of M-bar
        (the side the boxes stand out of).
        """
        return frozen_array(fold_angles(self.M, self.topology))

    def summary(self) -> str:
        m = self.metrics
        verdict = "converged" if self.converged else "NOT converged (" + ", ".join(self.failed) + ")"
        return (f"{self.kind} kirigami: {self.topology.n_vertices} vertices, {self.topology.n_faces} faces, "
                f"{self.iterations} iterations, {self.seconds:.2f} s -- {verdict}; "
                f"L-Err {m.l_err:.2e}, Pl-Err {m.planarity_max:.2e}/{m.planarity_avg:.2e}, "
                f"Pr-Err {m.surface_err_max:.2e}/{m.surface_err_avg:.2e}, closure {m.closure_max:.2e}"
                + self._cut_summary() + self._diagnosis_summary())

    def _diagnosis_summary(self) -> str:
        diagnosis = self.parameters.get("diagnosis")
        return f"\nwhat to change -- {diagnosis['summary']}" if diagnosis else ""

    def _cut_summary(self) -> str:
        text = ""
        lines = self.parameters.get("umbilic_cuts")
        if lines:
            vertices = sorted({int(line[0]) for line in lines})
            text = (f"; M-bar cut along {len(lines)} mesh lines at vertex {', '.join(map(str, vertices))} "
                    "(valence >= 6, see kinds.needs.umbilic_cuts)")
        automatic = self.parameters.get("auto_cuts")
        if automatic:
            text += f"\nautomatic cuts -- {automatic['summary']}"
        lines_after = (("auto_cuts_dropped", "automatic cuts -- "), ("repair", ""), ("height_retry", ""))
        for key, prefix in lines_after:
            if self.parameters.get(key):
                text += f"\n{prefix}{self.parameters[key]}"
        return text


def fold_angles(M: np.ndarray, topology: KirigamiTopology) -> np.ndarray:
    """See :attr:`KirigamiResult.fold_angles`."""
    edges, edge_faces = topology.edges, topology.edge_faces
    angles = np.zeros(len(edges))
    fold = topology.fold_edges
    n = quad_normals(M[topology.faces])
    f1, f2 = edge_faces[fold, 0], edge_faces[fold, 1]
    a, b = edges[fold, 0], edges[fold, 1]
    e = unit(M[b] - M[a])
    n1, n2 = n[f1], n[f2]
    angles[fold] = np.arctan2(np.einsum("ij,ij->i", np.cross(n1, n2), e), np.einsum("ij,ij->i", n1, n2))
    return angles
