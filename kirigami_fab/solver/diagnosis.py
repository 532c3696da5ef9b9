"""What to change when a solve did not converge: one cause class, one remedy, the faces at fault.

Cause classes (first that applies):

* ``not a principal net`` (CB, C and the support kinds on a base mesh far from one): remesh it
  with ``kirigami-fab base INPUT --field principal``;
* ``distortion``: flipped or overlapping faces of M-bar over many cells, or a stalled fit where
  the unfolding expands far more in some cells than in others: cut the base mesh open along the
  mesh line from the most expanded cell to the boundary (a ``--cut`` polyline is given), or raise
  the height;
* ``local defects``: a few flipped or overlapping faces: raise the height there or refine the mesh;
* ``collisions``: boxes of the folded M intersect: lower the height or use a finer mesh;
* ``off the surface``: base vertices leave the design surface (Pr-Err): a finer mesh or
  ``--proximity surface``;
* ``flat boxes``: boxes of (nearly) zero height: raise the height;
* ``stalled``: the errors are too large with none of the above: more iterations when the LM ran
  out of them, otherwise (it stopped improving) a finer mesh or higher boxes.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..mesh.quadmesh import QuadMesh
from ..tolerances import Tolerances
from ..mesh.combinatorics import straight_line, vertex_ring
from .verify import flipped_faces, overlapping_pairs
from ..mesh.proximity import as_proximity
from .verify import surface_distances
from .lm import OUT_OF_ITERATIONS

#: at most this share of the base faces (and at least 4 faces) at fault is a local defect
LOCAL_SHARE = 0.03
#: a stalled fit whose expansion eta^2 / edge spans more than this ratio (max over median) is distortion
DISTORTION_SPREAD = 4.0
MAX_LISTED = 200


@dataclass(frozen=True)
class Diagnosis:
    cause: str
    remedy: str
    base_faces: tuple            # base faces at fault (indices of the solved base mesh)
    cut: tuple = ()              # a suggested cut (base-vertex polyline), when the cause is distortion

    @property
    def line(self) -> str:
        return f"{self.cause}: {self.remedy}"

    def as_dict(self) -> dict:
        return {"cause": self.cause, "remedy": self.remedy, "summary": self.line,
                "base_faces": list(self.base_faces[:MAX_LISTED]), "n_base_faces": len(self.base_faces),
                "cut": list(self.cut)}


def _faces_text(faces) -> str:
    faces = sorted(int(f) for f in faces)
    shown = ", ".join(map(str, faces[:8]))
    return f"base face{'s' if len(faces) > 1 else ''} {shown}{' ...' if len(faces) > 8 else ''}"


def cut_to_boundary(base: QuadMesh, face: int) -> np.ndarray | None:
    """The shortest straight mesh line from a corner of ``face`` to the boundary.

    As a polyline from the boundary to that corner (a slit ``solve --cut`` opens in M-bar and
    closes in M).
    """
    best = None
    boundary = np.asarray(base.boundary_vertices)
    for v in base.faces[face]:
        v = int(v)
        if boundary[v]:
            continue
        for w in vertex_ring(base, v):
            line, end = straight_line(base, v, int(w))
            if end == "boundary" and (best is None or len(line) < len(best)):
                best = line
    return None if best is None else best[::-1].copy()


def diagnose(result, *, tolerances: Tolerances, eta2: np.ndarray | None = None,
             vertex_surface_error: np.ndarray | None = None, principal: dict | None = None,
             principal_faces=()) -> Diagnosis | None:
    """The diagnosis of a non-converged ``result`` (None when it converged).

    ``eta2`` (m,) expansion of every base face from the correspondence; ``vertex_surface_error``
    (n,) distance of every base vertex to the reference / bbox diagonal; ``principal`` the
    principal-net measure of the base mesh (kinds.needs.principal_net_measure) for the kinds
    that ask for one, ``principal_faces`` the base faces off a principal net (kinds.needs.faces_off_principal).
    """
    if result.converged:
        return None
    t, base, m = result.topology, result.base, result.metrics
    faces_base = t.face_base
    n_base = base.n_faces
    height = float(result.parameters.get("height", 0.3))
    iterations = int(result.parameters.get("iterations_max", result.iterations))
    if principal is not None and not principal.get("principal", True):
        bad = np.asarray(principal_faces, dtype=np.int64)
        return Diagnosis("not a principal net",
                         f"a {t.kind} kirigami needs a principal curvature net; remesh the design with "
                         "`kirigami-fab base INPUT --field principal --out B.obj` and solve B.obj "
                         f"({len(bad)} of {n_base} faces off: {_faces_text(bad)})" if len(bad) else
                         f"a {t.kind} kirigami needs a principal curvature net; remesh the design with "
                         "`kirigami-fab base INPUT --field principal --out B.obj` and solve B.obj",
                         tuple(int(f) for f in bad))
    edges = t.edges
    L = np.linalg.norm(result.M[edges[:, 1]] - result.M[edges[:, 0]], axis=1)
    mean_edge = float(L[L > 0].mean())
    flipped = flipped_faces(result.Mbar, t.faces, tolerances.zero_area * mean_edge**2)
    overlapping = overlapping_pairs(result.Mbar, t.faces) if m.overlapping_pairs else np.zeros((0, 2), int)
    sheet_faces = np.unique(np.concatenate([faces_base[flipped], faces_base[overlapping.ravel()]]))
    stalled = not (m.l_err <= tolerances.l_err and m.planarity_max <= tolerances.planarity_max)
    relative = None
    if eta2 is not None:
        cell = np.linalg.norm(np.asarray(base.vertices)[np.roll(base.faces, -1, 1)]
                              - np.asarray(base.vertices)[base.faces], axis=2).mean(axis=1)
        relative = np.asarray(eta2) / cell
        boxes = relative > 0
        spread = (float(relative[boxes].max() / max(np.median(relative[boxes]), 1e-12)) if boxes.any() else 1.0)
    else:
        spread = 1.0
    local_limit = max(4, int(LOCAL_SHARE * n_base))
    if len(sheet_faces) > local_limit or (stalled and spread > DISTORTION_SPREAD and not len(sheet_faces) == 0):
        worst = int(np.argmax(relative)) if relative is not None else int(sheet_faces[0])
        cut = cut_to_boundary(base, worst)
        where = (f"--cut {','.join(map(str, cut.tolist()))}" if cut is not None else "a --cut from the boundary")
        return Diagnosis("distortion",
                         (f"the boxes' expansion varies {spread:.1f}x over the cells and " if spread >= 1.5 else "")
                         + f"{len(sheet_faces)} cells of M-bar flip or overlap ({_faces_text(sheet_faces)}); cut the base "
                         f"mesh open where it "
                         f"expands most ({where}, through base face {worst}), or raise the height "
                         f"(--height {2 * height:.2g})",
                         tuple(int(f) for f in sheet_faces), tuple(cut.tolist()) if cut is not None else ())
    if len(sheet_faces):
        return Diagnosis("local defects",
                         f"{len(sheet_faces)} cells of M-bar flip or overlap ({_faces_text(sheet_faces)}); raise the height "
                         f"(--height {1.5 * height:.2g}) or use a finer mesh there",
                         tuple(int(f) for f in sheet_faces))
    if m.colliding_pairs:
        pairs = np.asarray(result.parameters.get("colliding_base_faces", []), dtype=np.int64).reshape(-1, 2)
        colliding = np.unique(pairs)
        return Diagnosis("collisions",
                         f"boxes of the folded kirigami intersect ({_faces_text(colliding)}); lower the height "
                         f"(--height {height / 1.5:.2g}) or use a finer mesh",
                         tuple(int(f) for f in colliding))
    if not m.surface_err_max <= tolerances.surface_err_max:
        off = np.zeros(0, dtype=np.int64)
        if vertex_surface_error is not None:
            far = np.asarray(vertex_surface_error) > tolerances.surface_err_max
            off = np.flatnonzero(far[base.faces].any(axis=1))
        return Diagnosis("off the surface",
                         f"base vertices leave the design surface by up to {m.surface_err_max:.1e} of its size "
                         f"({_faces_text(off) if len(off) else 'see Pr-Err'}); use a finer mesh or --proximity surface",
                         tuple(int(f) for f in off))
    if not m.box_height_min > tolerances.min_box_height:
        return Diagnosis("flat boxes", f"boxes of (nearly) zero height; raise the height (--height {1.5 * height:.2g})", ())
    if result.face_planarity is not None:
        worst = np.unique(faces_base[np.asarray(result.face_planarity) > tolerances.planarity_max])
    else:
        worst = np.zeros(0, dtype=np.int64)
    return Diagnosis("stalled",
                     f"L-Err {m.l_err:.1e}, Pl-Err {m.planarity_max:.1e} after {result.iterations} iterations"
                     + (f" ({_faces_text(worst)} least planar)" if len(worst) else "")
                     + _stalled_remedy(result, iterations, height),
                     tuple(int(f) for f in worst))


def _stalled_remedy(result, iterations: int, height: float) -> str:
    # more iterations help only a fit cut short; one that stopped improving needs another mesh or height
    message = str(result.parameters.get("lm_message", ""))
    if not message or message == OUT_OF_ITERATIONS:
        return f"; allow more iterations (--iterations {2 * iterations}) or use a finer mesh"
    return (f"; the fit stopped improving ({message}), so more iterations will not help: use a finer mesh "
            f"there or raise the height (--height {1.5 * height:.2g})")


def attach_diagnosis(result, reference, tolerances: Tolerances, eta2=None, principal=None,
                     principal_faces=()) -> Diagnosis | None:
    """Diagnose a non-converged ``result`` and store it in ``result.parameters['diagnosis']``.

    report.json carries it; the preview marks its faces.
    """
    reference = as_proximity(reference)
    errors = surface_distances(result.B, reference) / reference.bbox_diagonal
    diagnosis = diagnose(result, tolerances=tolerances, eta2=eta2, vertex_surface_error=errors, principal=principal,
                         principal_faces=principal_faces)
    if diagnosis is not None:
        result.parameters["diagnosis"] = diagnosis.as_dict()
    return diagnosis
