"""Exact reference kirigami for tests of everything downstream of the solver."""
from __future__ import annotations

import numpy as np

from .mesh.quadmesh import QuadMesh
from .result import KirigamiResult, Metrics
from .kinds import build_topology, get_kind
from .solver.initialization import initial_kirigami
from .tolerances import DEFAULT_TOLERANCES, Tolerances


def flat_grid(nu: int, nv: int, edge: float = 20.0) -> QuadMesh:
    """A flat (nu x nv)-face square grid in the xy-plane, faces counter-clockwise."""
    x, y = np.meshgrid(np.arange(nu + 1) * edge, np.arange(nv + 1) * edge, indexing="xy")
    vertices = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="xy")
    k = (j * (nu + 1) + i).ravel()
    faces = np.column_stack([k, k + 1, k + nu + 2, k + nu + 1])
    return QuadMesh(vertices, faces, grid_shape=(nv + 1, nu + 1), name="flat", source="flat grid")


def flat_box_kirigami(nu: int = 3, nv: int = 3, kind: str = "B", sf: float = 0.5, edge: float = 20.0,
                      height: float | None = None) -> KirigamiResult:
    """Boxes of height ``height`` (default edge/3) on a flat grid: M and M-bar exactly isometric."""
    base = flat_grid(nu, nv, edge)
    spec = get_kind(kind)
    topology = build_topology(base, spec)
    h = edge / 3 if height is None else height
    d = 0.5 * edge * (1 - sf)
    eta2 = np.hypot(h, d) - d
    growth = eta2 if spec.checkerboard else 2 * eta2    # B-bar edge = a + eta_j^2 + eta_l^2
    Bbar = base.vertices[:, :2] * (edge + growth) / edge
    eta2_faces = np.where(np.isin(np.arange(base.n_faces), topology.box_faces), eta2, 0.0)
    M, Mbar = initial_kirigami(topology, base.faces, base.vertices, Bbar, eta2_faces, np.full(base.n_faces, sf))
    metrics = Metrics(l_err=0.0, planarity_max=0.0, planarity_avg=0.0, surface_err_max=0.0, surface_err_avg=0.0,
                      closure_max=0.0, flipped_faces=0, overlapping_pairs=0, box_height_min=h / edge,
                      box_height_max=h / edge)
    return KirigamiResult(topology=topology, base=base, M=M, Mbar=Mbar, B=base.vertices, Bbar=Bbar, metrics=metrics,
                          converged=True, failed=(), iterations=0, seconds=0.0,
                          parameters={"type": spec.name, "sf": sf, "edge": edge, "height": h})


def fan_mesh(n: int, radius: float = 30.0, bend: float = 0.002) -> QuadMesh:
    """n quads around a centre vertex of valence n (an extraordinary vertex), gently curved."""
    angles = np.arange(n) * 2 * np.pi / n
    mids = np.column_stack([radius * np.cos(angles), radius * np.sin(angles)])
    corners = 1.5 * radius * np.column_stack([np.cos(angles + np.pi / n), np.sin(angles + np.pi / n)])
    xy = np.concatenate([[[0.0, 0.0]], mids, corners])
    z = bend * (xy[:, 0] ** 2 - 0.5 * xy[:, 1] ** 2)
    k = np.arange(n)
    faces = np.column_stack([np.zeros(n, int), 1 + k, 1 + n + k, 1 + (k + 1) % n])
    return QuadMesh(np.column_stack([xy, z]), faces, name=f"fan{n}", source=f"fan{n}")


def random_rigid_motion(rng) -> tuple[np.ndarray, np.ndarray]:
    """(R, t): a random rotation (det +1) and a translation of tens of millimetres."""
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1
    return q, rng.normal(scale=50.0, size=3)


def assert_matches_golden(data: bytes, path) -> None:
    """``data`` equals the golden file ``path`` byte for byte; with KIRIGAMI_FAB_UPDATE_GOLDEN=1
    the file is rewritten first (after a deliberate change: check the diff)."""
    import os
    from pathlib import Path

    path = Path(path)
    if os.environ.get("KIRIGAMI_FAB_UPDATE_GOLDEN") == "1":
        path.write_bytes(data)
    # raised, not asserted: python -O must not turn the comparison off
    if not path.is_file():
        raise AssertionError(f"missing golden file {path.name}; run with KIRIGAMI_FAB_UPDATE_GOLDEN=1")
    if data != path.read_bytes():
        raise AssertionError(f"{path.name} differs from the golden file")


def assert_converged(result: KirigamiResult, tolerances: Tolerances = DEFAULT_TOLERANCES) -> None:
    """The verdict is "converged" and the metrics agree with it: L-Err, Pl-Err, Pr-Err and closure
    within ``tolerances``, no flipped or overlapping faces of M-bar, no colliding faces of M, boxes
    standing. Raises AssertionError naming every check that does not hold."""
    m = result.metrics
    problems = [f"not converged: {'; '.join(result.failed)}"] if not result.converged else []
    for name, value, bound in (("L-Err", m.l_err, tolerances.l_err),
                               ("Pl-Err", m.planarity_max, tolerances.planarity_max),
                               ("Pr-Err", m.surface_err_max, tolerances.surface_err_max),
                               ("closure", m.closure_max, tolerances.closure)):
        if not value <= bound:
            problems.append(f"{name} {value:.2e} > {bound:.0e}")
    for name in ("flipped_faces", "overlapping_pairs", "colliding_pairs"):
        if getattr(m, name):
            problems.append(f"{getattr(m, name)} {name.replace('_', ' ')}")
    if not m.box_height_min > tolerances.min_box_height:
        problems.append(f"box height {m.box_height_min:.2e} <= {tolerances.min_box_height:.0e}")
    if problems:
        raise AssertionError("; ".join(problems))
