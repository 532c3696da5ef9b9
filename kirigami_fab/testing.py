"""Exact reference kirigami for tests of everything downstream of the solver."""
from __future__ import annotations

import os
import struct
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from .kinds import build_topology, get_kind
from .mesh.samples import flat_grid
from .result import KirigamiResult, Metrics
from .solver.blocks import LinearBlock
from .solver.initialization import initial_kirigami
from .tolerances import DEFAULT_TOLERANCES, Tolerances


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


def random_rigid_motion(rng) -> tuple[np.ndarray, np.ndarray]:
    """(R, t): a random rotation (det +1) and a translation of tens of millimetres."""
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1
    return q, rng.normal(scale=50.0, size=3)


def assert_matches_golden(data: bytes, path) -> None:
    """``data`` equals the golden file ``path`` byte for byte.

    With KIRIGAMI_FAB_UPDATE_GOLDEN=1 the file is rewritten first (after a deliberate change:
    check the diff).
    """
    path = Path(path)
    if os.environ.get("KIRIGAMI_FAB_UPDATE_GOLDEN") == "1":
        path.write_bytes(data)
    # raised, not asserted: python -O must not turn the comparison off
    if not path.is_file():
        raise AssertionError(f"missing golden file {path.name}; run with KIRIGAMI_FAB_UPDATE_GOLDEN=1")
    if data != path.read_bytes():
        raise AssertionError(f"{path.name} differs from the golden file")


def assert_converged(result: KirigamiResult, tolerances: Tolerances = DEFAULT_TOLERANCES) -> None:
    """The verdict is "converged" and the metrics agree with it.

    L-Err, Pl-Err, Pr-Err and closure within ``tolerances``, no flipped or overlapping faces of
    M-bar, no colliding faces of M, boxes standing. Raises AssertionError naming every check that
    does not hold.
    """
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


def check_jacobian(block, x, *, rtol: float = 1e-6, step: float = 1e-6) -> None:
    """The block's Jacobian at ``x`` equals central finite differences of its residual.

    ``block`` is a :class:`~kirigami_fab.solver.blocks.NonlinearBlock` (its COO Jacobian, whose
    residual must have ``n_rows`` entries) or a :class:`~kirigami_fab.solver.blocks.LinearBlock`
    (its matrix ``A``). Every entry must agree within ``rtol`` times the largest finite-difference
    entry, which must not be zero: at a point where the block is flat any Jacobian would pass.
    Raises AssertionError naming the worst entry.
    """
    x = np.asarray(x, dtype=np.float64)
    n = len(x)
    if isinstance(block, LinearBlock):
        J, residual = block.A.toarray(), block.residual
    else:
        jac = block.evaluate(x)
        if jac.r.shape != (block.n_rows,):
            raise AssertionError(f"{block.name}: residual of shape {jac.r.shape}, expected ({block.n_rows},)")
        J = sp.coo_matrix((jac.vals, (jac.rows, jac.cols)), shape=(block.n_rows, n)).toarray()

        def residual(y):
            return block.evaluate(y).r
    columns = []
    for k in range(n):
        e = np.zeros(n)
        e[k] = step
        columns.append((residual(x + e) - residual(x - e)) / (2 * step))
    J_fd = np.column_stack(columns)
    scale = float(np.abs(J_fd).max())
    if not scale > 0:
        raise AssertionError(f"{block.name}: the finite-difference Jacobian is zero at x; test where the block acts")
    error = np.abs(J - J_fd)
    if not error.max() <= rtol * scale:
        i, j = np.unravel_index(np.argmax(error), error.shape)
        raise AssertionError(f"{block.name}: Jacobian entry ({i}, {j}) is {J[i, j]:.6e}, finite differences give "
                             f"{J_fd[i, j]:.6e} (difference {error[i, j]:.1e} > {rtol:g} x {scale:.1e})")


# ---- fault inputs: mesh files the readers accept, and degenerate ones (issue 14 fuzz tests) ----
#: defects :func:`fault_mesh_file` can put into a small grid
FAULT_DEFECTS = ("none", "unused_vertex", "coincident_corner", "vertex_contact", "single_triangle",
                 "collinear_face", "flipped_face", "shared_edge_3", "cut_polyline", "bad_polyline")
FAULT_FORMATS = ("obj", "stl-ascii", "stl-binary", "obj-triangles")


def fault_mesh_file(nu: int, nv: int, *, bumps: float = 0.0, scale: float = 1.0, defect: str = "none",
                    fmt: str = "obj", seed: int = 0) -> tuple[str, bytes]:
    """(file name, bytes) of a small wavy (nu x nv) grid of ``scale`` mm edges with one ``defect``.

    Written as ``fmt`` (quads as OBJ, or triangles as OBJ / ASCII STL / binary STL).
    """
    rng = np.random.default_rng(seed)
    grid = flat_grid(nu, nv, edge=1.0)
    vertices = np.asarray(grid.vertices, dtype=np.float64).copy()
    vertices[:, 2] = bumps * rng.standard_normal(len(vertices))
    faces = np.asarray(grid.faces).tolist()
    polylines: list[list[int]] = []
    if defect == "unused_vertex":
        vertices = np.vstack([vertices, [[0.5, 0.5, 3.0]]])
    elif defect == "coincident_corner":
        f = faces[int(rng.integers(len(faces)))]
        vertices[f[1]] = vertices[f[0]]
    elif defect == "vertex_contact":
        n = len(vertices)
        corner = vertices[faces[-1][2]]
        vertices = np.vstack([vertices, corner + [1, 0, 0], corner + [1, 1, 0], corner + [0, 1, 0]])
        faces.append([faces[-1][2], n, n + 1, n + 2])
    elif defect == "single_triangle":
        vertices, faces = vertices[:3].copy(), [[0, 1, 2]]
        vertices[2] = [0.0, 1.0, 0.0]
    elif defect == "collinear_face":
        f = faces[0]
        vertices[f[2]] = 2 * vertices[f[1]] - vertices[f[0]]
        vertices[f[3]] = 3 * vertices[f[1]] - 2 * vertices[f[0]]
    elif defect == "flipped_face":
        faces[-1] = faces[-1][::-1]
    elif defect == "shared_edge_3":
        n = len(vertices)
        a, b = faces[0][0], faces[0][1]
        vertices = np.vstack([vertices, vertices[a] + [0, 0, 1], vertices[b] + [0, 0, 1]])
        faces.append([a, b, n + 1, n])
    elif defect == "cut_polyline":
        polylines.append(list(range(min(nu, 2) + 1)))
    elif defect == "bad_polyline":
        polylines.append([0, len(vertices) + 5])
    vertices = vertices * scale
    name = f"fault-{defect}-{nu}x{nv}"
    if fmt == "obj":
        text = format_fault_obj(vertices, faces, polylines)
        return name + ".obj", text.encode()
    triangles = [t for f in faces for t in ([f] if len(f) == 3 else [[f[0], f[1], f[2]], [f[0], f[2], f[3]]])]
    if fmt == "obj-triangles":
        return name + ".obj", format_fault_obj(vertices, triangles, polylines).encode()
    if fmt == "stl-ascii":
        lines = ["solid fault"]
        for t in triangles:
            lines += ["facet normal 0 0 0", "outer loop", *(f"vertex {x!r} {y!r} {z!r}" for x, y, z in vertices[t]),
                      "endloop", "endfacet"]
        return name + ".stl", ("\n".join(lines + ["endsolid fault"]) + "\n").encode()
    data = bytearray(b"fault".ljust(80, b" ") + struct.pack("<I", len(triangles)))
    with np.errstate(over="ignore"):                 # float32 STL: huge scales become inf, on purpose
        single = vertices.astype(np.float32)
    for t in triangles:
        data += struct.pack("<12fH", 0, 0, 0, *single[t].ravel(), 0)
    return name + ".stl", bytes(data)


def format_fault_obj(vertices, faces, polylines=()) -> str:
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in np.asarray(vertices, dtype=float).tolist()]
    lines += ["f " + " ".join(str(i + 1) for i in f) for f in faces]
    lines += ["l " + " ".join(str(i + 1) for i in p) for p in polylines]
    return "\n".join(lines) + "\n"


def clean_exit_problem(code: int, err: str) -> str | None:
    """What is wrong with a CLI run's ending, or None when it ended cleanly."""
    if code < 0:
        return f"killed by signal {-code}"
    if code not in (0, 1, 2):
        return f"exit code {code}"
    if "Traceback" in err:
        return "traceback"
    lines = err.strip().splitlines()
    others = [line for line in lines if not line.startswith("kirigami-fab: warning: ")]
    if len(others) > 1:
        return f"{len(others)} stderr lines"
    if code == 2 and (len(lines) != 1 or not lines[0].startswith("kirigami-fab: error: ")):
        return "exit 2 without exactly one error line"
    return None


def solve_with_kind_changes(design, kind: str, options=None, **changes) -> KirigamiResult:
    """``pipeline.solve`` with the kind's :class:`~kirigami_fab.kinds.KindSpec` fields ``changes`` for this call.

    To compare a solve with and without one of the kind's settings; warnings silenced.
    """
    import warnings
    from dataclasses import replace

    from . import pipeline
    from .kinds import registry

    spec = get_kind(kind)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        registry._KINDS[spec.name] = replace(spec, **changes)
        try:
            return pipeline.solve(design, spec.name, options)
        finally:
            registry._KINDS[spec.name] = spec
