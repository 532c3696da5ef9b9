"""Convergence on designs the solver was not tuned on: success rate per kind, failure classes, time.

    .venv/bin/python benchmarks/corpus.py [--quick] [--slice 0:20] [--kinds B,CB,C] [--results FILE]
    .venv/bin/python benchmarks/corpus.py --summarise FILE [FILE ...]
    .venv/bin/python benchmarks/corpus.py --list

Every design runs through the command line as a user would: a quad OBJ straight into
``kirigami-fab solve``; a triangle surface (closed surfaces, noisy scans, CAD parts) first
through ``kirigami-fab base --field principal`` (with ``--for CB`` / ``--for C`` for those kinds), then
``kirigami-fab solve B.obj --reference INPUT`` as base's output says. Convergence is judged from the WRITTEN files
(M.obj, Mbar.obj, B.obj, the closing pairs of report.json), not from the report's verdict:
L-Err, Pl-Err, closure, Pr-Err (against the design's own surface: the analytic surface, or the
input triangles), flipped and overlapping faces of M-bar are recomputed; only the collision count
and the box heights are read from report.json. Rows go to ``--results`` as tab-separated lines
(one per run, written as they finish), so slices run at different times can be summarised together.

Families: analytic principal nets over wide domains and with uneven parameter spacing, surfaces of
revolution with strong profiles, ellipsoid and torus patches of several extents, molding surfaces,
a Dupin cyclide, height fields (B only: they are not principal nets), closed surfaces, noisy
scans, CAD parts made with cadquery (loft, sweep, revolve, fillet) and a FreeCAD B-spline face
sampled as the workbench samples a Part face (through freecadcmd when it runs, else the same
B-spline built with scipy).
"""
from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

SIZE = 200.0          # mm, largest extent of every design
PRINCIPAL_KINDS = ("B", "CB", "C")


# ---- analytic surfaces ---------------------------------------------------------------------------
def enneper(u, v):
    return np.stack([u - u**3 / 3 + u * v**2, v - v**3 / 3 + u**2 * v, u**2 - v**2], axis=-1)


def torus(R, r):
    return lambda u, v: np.stack([(R + r * np.cos(v)) * np.cos(u), (R + r * np.cos(v)) * np.sin(u), r * np.sin(v)], -1)


def ellipsoid(a, b, c):
    def f(u, v):
        x = np.sqrt(np.maximum(a * (a - u) * (a - v) / ((a - b) * (a - c)), 0))
        y = np.sqrt(np.maximum(b * (b - u) * (b - v) / ((b - a) * (b - c)), 0))
        z = np.sqrt(np.maximum(c * (c - u) * (c - v) / ((c - a) * (c - b)), 0))
        return np.stack([x, y, z], -1)
    return f


def revolution(radius, height):
    """Meridians and parallels of x = (r(v) cos u, r(v) sin u, z(v)): a principal net for any profile."""
    return lambda u, v: np.stack([radius(v) * np.cos(u), radius(v) * np.sin(u), height(v) + 0 * u], -1)


def molding(a, b, p, q):
    """Molding surface over the ellipse (a cos u, b sin u): c(u) + p(v) n(u) + q(v) e_z (F = M = 0)."""
    def f(u, v):
        c = np.stack([a * np.cos(u), b * np.sin(u)], -1)
        t = np.stack([-a * np.sin(u), b * np.cos(u)], -1)
        n = np.stack([t[..., 1], -t[..., 0]], -1) / np.linalg.norm(t, axis=-1, keepdims=True)
        xy = c + p(v)[..., None] * n
        return np.concatenate([xy, q(v)[..., None] + 0 * u[..., None]], -1)
    return f


def cyclide(R, r, centre):
    """A Dupin cyclide: the torus (u, v) net inverted in the unit sphere about ``centre`` (curvature
    lines map to curvature lines)."""
    base = torus(R, r)

    def f(u, v):
        x = base(u, v) - np.asarray(centre)
        return x / np.sum(x * x, axis=-1, keepdims=True)
    return f


def heightfield(z):
    return lambda u, v: np.stack([u, v, z(u, v)], -1)


def graded(lo, hi, n, strength=0.0, kind="both"):
    """n + 1 parameter values from lo to hi; ``strength`` > 0 makes the spacing uneven (finer at
    both ends for 'both', growing geometrically for 'geometric')."""
    t = np.linspace(0.0, 1.0, n + 1)
    if strength > 0 and kind == "both":
        t = 0.5 * (np.tanh(strength * (2 * t - 1)) / np.tanh(strength) + 1)
    elif strength > 0 and kind == "geometric":
        t = (np.exp(strength * t) - 1) / (np.exp(strength) - 1)
    return lo + (hi - lo) * t


# ---- designs -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Design:
    name: str
    family: str
    kinds: tuple
    build: Callable          # (workdir) -> ("quad" | "tri", input path, reference (V, T))
    faces: int = 0           # target quads for `base` (triangle inputs)


def _scale(points: np.ndarray) -> float:
    p = points.reshape(-1, 3)
    return SIZE / float((p.max(axis=0) - p.min(axis=0)).max())


def _write_obj(path: Path, vertices, faces) -> None:
    lines = [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in vertices]
    lines += ["f " + " ".join(str(int(i) + 1) for i in f) for f in faces]
    path.write_text("\n".join(lines) + "\n")


def _grid_faces(nu: int, nv: int) -> np.ndarray:
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="xy")
    k = (j * (nu + 1) + i).ravel()
    return np.column_stack([k, k + 1, k + nu + 2, k + nu + 1])


def _grid_triangles(nu: int, nv: int) -> np.ndarray:
    q = _grid_faces(nu, nv)
    return np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]])


def param_grid(name, family, f, us, vs, kinds=PRINCIPAL_KINDS, ref_domain=None) -> Design:
    """A quad design sampled from f on the parameter values us x vs (a principal net where f's
    parameter lines are curvature lines); the reference is f sampled 6x finer over ``ref_domain``
    (default: the design's own domain)."""
    us, vs = np.asarray(us, float), np.asarray(vs, float)

    def build(workdir: Path):
        u, v = np.meshgrid(us, vs, indexing="xy")
        points = f(u, v)
        scale = _scale(points)
        path = workdir / f"{name}.obj"
        _write_obj(path, points.reshape(-1, 3) * scale, _grid_faces(len(us) - 1, len(vs) - 1))
        u0, u1, v0, v1 = ref_domain or (us[0], us[-1], vs[0], vs[-1])
        nu, nv = 6 * (len(us) - 1), 6 * (len(vs) - 1)
        ru, rv = np.meshgrid(np.linspace(u0, u1, nu + 1), np.linspace(v0, v1, nv + 1), indexing="xy")
        return "quad", path, (f(ru, rv).reshape(-1, 3) * scale, _grid_triangles(nu, nv))
    return Design(name, family, tuple(kinds), build)


def tri_design(name, family, make, faces=200, kinds=PRINCIPAL_KINDS) -> Design:
    """A triangle surface (vertices, triangles) from ``make()``, scaled to SIZE; solved after
    ``kirigami-fab base --field principal --faces N``; the reference is the input itself."""
    def build(workdir: Path):
        V, T = make()
        V = np.asarray(V, float)
        V = (V - V.mean(axis=0)) * _scale(V)
        path = workdir / f"{name}.obj"
        _write_obj(path, V, T)
        return "tri", path, (V, np.asarray(T))
    return Design(name, family, tuple(kinds), build, faces)


def _sample_tri(f, u0, u1, v0, v1, n=48, noise=0.0, seed=0):
    """f sampled as triangles (coincident samples, as on a closed parameter line, merged), plus
    normal noise of ``noise`` times the size."""
    def make():
        import trimesh
        rng = np.random.default_rng(seed)
        u, v = np.meshgrid(np.linspace(u0, u1, n + 1), np.linspace(v0, v1, n + 1), indexing="xy")
        P = f(u, v).reshape(-1, 3)
        P = P / ((P.max(0) - P.min(0)).max())
        m = trimesh.Trimesh(P, _grid_triangles(n, n), process=True)
        m.merge_vertices()
        P = np.array(m.vertices)
        if noise:
            P = P + noise * rng.standard_normal(len(P))[:, None] * m.vertex_normals
        return P, np.asarray(m.faces)
    return make


def _trimesh(builder):
    def make():
        m = builder()
        return np.asarray(m.vertices), np.asarray(m.faces)
    return make


def _cadquery(builder, tolerance=0.6, faces_selector=None):
    """Tessellate a cadquery shape (or its faces picked by ``faces_selector``)."""
    def make():
        shape = builder()
        target = shape if faces_selector is None else faces_selector(shape)
        solids = target.vals() if hasattr(target, "vals") else [target]
        V, T, off = [], [], 0
        for s in solids:
            vs, ts = s.tessellate(tolerance, 0.3)
            V.append(np.array([(p.x, p.y, p.z) for p in vs]))
            T.append(np.array(ts) + off)
            off += len(vs)
        import trimesh

        from kirigami_fab.mesh.trisurface import canonical_order

        m = trimesh.Trimesh(np.concatenate(V), np.concatenate(T), process=True)
        m.merge_vertices()
        vertices, triangles = canonical_order(m.vertices, m.faces)
        m = trimesh.Trimesh(vertices, triangles, process=False)
        # CAD tessellations are coarse and uneven: split to about 1/25 of the part's size
        extent = float(np.ptp(m.vertices, axis=0).max())
        vertices, triangles = trimesh.remesh.subdivide_to_size(m.vertices, m.faces, extent / 25)
        return np.asarray(vertices), np.asarray(triangles)
    return make


def cad_loft():
    import cadquery as cq
    return cq.Workplane("XY").rect(80, 80).workplane(offset=60).circle(30).loft(combine=True).faces("not(<Z or >Z)")


def cad_loft_oval():
    import cadquery as cq
    # held out (session 7, added after the corner floor of `base`): a loft from a rectangle to an ellipse
    return cq.Workplane("XY").rect(100, 60).workplane(offset=50).ellipse(35, 20).loft(combine=True) \
        .faces("not(<Z or >Z)")


def cad_sweep():
    import cadquery as cq
    path = cq.Workplane("XZ").spline([(0, 0), (40, 30), (90, 20), (130, 60)])
    return cq.Workplane("XY").circle(15).sweep(path).faces("not(<X or >X)")


def cad_elbow():
    import cadquery as cq
    # a thinner tube along a tighter S-bend than cad_sweep (held out: added with the collision repair)
    path = cq.Workplane("XZ").spline([(0, 0), (30, 40), (70, 10), (100, 50)])
    return cq.Workplane("XY").circle(11).sweep(path).faces("not(<X or >X)")


def cad_revolve():
    import cadquery as cq
    profile = (cq.Workplane("XZ").moveTo(0, 0).lineTo(30, 0).spline([(45, 30), (25, 60), (35, 90)], includeCurrent=True)
               .lineTo(0, 90).close())
    return profile.revolve(180, (0, 0, 0), (0, 1, 0)).faces("not(%PLANE)")


def cad_fillet_box():
    import cadquery as cq
    return cq.Workplane("XY").box(120, 80, 40).edges("|Z or >Z").fillet(15).faces("not(<Z)")


def cad_bottle():
    import cadquery as cq
    # held out (session 6): a revolved bottle with a shoulder and a neck, half a turn
    profile = (cq.Workplane("XZ").moveTo(0, 0).lineTo(35, 0).lineTo(35, 60)
               .spline([(20, 85), (12, 100)], includeCurrent=True).lineTo(12, 115).lineTo(0, 115).close())
    return profile.revolve(180, (0, 0, 0), (0, 1, 0)).faces("not(%PLANE)")


def cad_bowl():
    import cadquery as cq
    # held out (session 6): a bowl with a rim, a quarter turn
    profile = (cq.Workplane("XZ").moveTo(0, 0).lineTo(25, 0)
               .spline([(50, 20), (60, 45)], includeCurrent=True).lineTo(66, 48).lineTo(0, 48).close())
    return profile.revolve(90, (0, 0, 0), (0, 1, 0)).faces("not(%PLANE)")


def cad_lampshade():
    import cadquery as cq
    # held out (session 7): a lampshade whose spline wall meets a short conical rim at a crease, a third of a turn
    profile = (cq.Workplane("XZ").moveTo(0, 0).lineTo(40, 0)
               .spline([(30, 30), (45, 55)], includeCurrent=True).lineTo(50, 60).lineTo(0, 60).close())
    return profile.revolve(120, (0, 0, 0), (0, 1, 0)).faces("not(%PLANE)")


def cad_fillet_face():
    import cadquery as cq
    # one of the two fillets (both together are two separate pieces, which `base` refuses)
    return cq.Workplane("XY").box(100, 100, 60).edges(">Z and |X").fillet(40).faces("not(>Z or <Z or |X or |Y)") \
        .faces(">Y")


def _bspline_grid(samples=12):
    """The wavy 11 x 11 point grid of the issue, a B-spline interpolating it (cubic), sampled on
    its parameter rectangle with samples x samples faces, as the workbench's face_design does."""
    x = np.linspace(0, 200, 11)
    X, Y = np.meshgrid(x, x, indexing="xy")
    Z = 25 * np.sin(X / 200 * 2.2 * np.pi) * np.cos(Y / 200 * 1.4 * np.pi)
    grid = _freecad_bspline_grid(X, Y, Z, samples)
    if grid is None:
        from scipy.interpolate import RectBivariateSpline
        s = np.linspace(0, 1, samples + 1)
        t = np.linspace(0, 1, 11)
        splines = [RectBivariateSpline(t, t, C.T, kx=3, ky=3) for C in (X, Y, Z)]
        grid = np.stack([sp(s, s).T for sp in splines], -1)
    return grid


FREECAD_SCRIPT = r"""
import sys, json
import numpy as np
import FreeCAD, Part
pts = json.load(open(sys.argv[-3]))
n = int(sys.argv[-2])
surface = Part.BSplineSurface()
surface.interpolate([[FreeCAD.Vector(*p) for p in row] for row in pts])
face = surface.toShape()
u0, u1, v0, v1 = face.ParameterRange
us, vs = np.linspace(u0, u1, n + 1), np.linspace(v0, v1, n + 1)
grid = [[tuple(face.valueAt(float(u), float(v))) for u in us] for v in vs]
json.dump(grid, open(sys.argv[-1], "w"))
"""


def _freecad_bspline_grid(X, Y, Z, samples):
    exe = shutil.which("freecadcmd")
    if exe is None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "bspline.py").write_text(FREECAD_SCRIPT)
        pts = np.stack([X, Y, Z], -1).transpose(1, 0, 2).tolist()
        (tmp / "in.json").write_text(json.dumps(pts))
        try:
            subprocess.run([exe, str(tmp / "bspline.py"), str(tmp / "in.json"), str(samples), str(tmp / "out.json")],
                           capture_output=True, timeout=60, check=True)
            return np.array(json.loads((tmp / "out.json").read_text()))
        except (subprocess.SubprocessError, OSError, ValueError):
            return None


def freecad_bspline(name="freecad_bspline", samples=12) -> Design:
    def build(workdir: Path):
        grid = _bspline_grid(samples)
        path = workdir / f"{name}.obj"
        nv, nu = grid.shape[0] - 1, grid.shape[1] - 1
        _write_obj(path, grid.reshape(-1, 3), _grid_faces(nu, nv))
        fine = _bspline_grid(6 * samples)
        return "quad", path, (fine.reshape(-1, 3), _grid_triangles(6 * samples, 6 * samples))
    return Design(name, "freecad", PRINCIPAL_KINDS, build)


def designs() -> list[Design]:
    pi = np.pi
    out = [
        # analytic principal nets, wide domains and uneven spacing
        param_grid("enneper_wide", "principal", enneper, graded(-1, 1, 12), graded(-1, 1, 12)),
        param_grid("enneper_08_14", "principal", enneper, graded(-0.8, 0.8, 14), graded(-0.8, 0.8, 14)),
        param_grid("enneper_graded", "principal", enneper, graded(-0.9, 0.9, 12, 1.5), graded(-0.9, 0.9, 12, 1.5)),
        param_grid("enneper_offcentre", "principal", enneper, graded(0.2, 1.1, 10), graded(-0.4, 0.5, 10)),
        param_grid("enneper_strip", "principal", enneper, graded(-1.1, 1.1, 16), graded(-0.25, 0.25, 4)),
        param_grid("torus_outer", "torus", torus(3, 1), graded(0, pi / 2, 10), graded(-pi / 3, pi / 3, 10)),
        param_grid("torus_inner", "torus", torus(2.5, 1), graded(0, pi / 3, 10), graded(0.6 * pi, 1.4 * pi, 12)),
        param_grid("torus_half", "torus", torus(2, 1), graded(0, pi, 16), graded(-pi / 2, pi / 2, 8)),
        param_grid("torus_fat", "torus", torus(1.5, 1), graded(0, pi / 2, 10), graded(-2 * pi / 3, 2 * pi / 3, 12)),
        param_grid("torus_graded", "torus", torus(2, 1), graded(0, pi / 2, 10, 1.2, "geometric"),
                   graded(-pi / 2, pi / 2, 12, 1.5)),
        param_grid("ellipsoid_small", "ellipsoid", ellipsoid(4, 2, 1), graded(1.2, 1.7, 10), graded(2.5, 3.5, 10)),
        param_grid("ellipsoid_wide", "ellipsoid", ellipsoid(4, 2, 1), graded(1.03, 1.95, 12), graded(2.05, 3.95, 12)),
        param_grid("ellipsoid_flat", "ellipsoid", ellipsoid(9, 4, 1), graded(1.5, 3.5, 10), graded(4.5, 8.0, 12)),
        param_grid("ellipsoid_graded", "ellipsoid", ellipsoid(4, 2, 1), graded(1.1, 1.9, 12, 1.2, "geometric"),
                   graded(2.2, 3.8, 12, 1.5)),
        # surfaces of revolution with strong profiles
        param_grid("rev_bulge", "revolution", revolution(lambda v: 1 + 0.6 * np.cos(pi * v), lambda v: 1.2 * v),
                   graded(-pi / 2, pi / 2, 12), graded(-1, 1, 12)),
        param_grid("rev_vase", "revolution", revolution(lambda v: 1 + 0.4 * np.sin(2 * pi * v), lambda v: 2 * v),
                   graded(0, pi / 2, 8), graded(-0.5, 0.5, 14)),
        param_grid("catenoid", "revolution", revolution(np.cosh, lambda v: v), graded(0, pi, 14), graded(-1.2, 1.2, 10)),
        param_grid("sphere_zone", "revolution", revolution(np.cos, np.sin), graded(0, pi / 2, 10), graded(-1.1, 1.1, 12)),
        param_grid("pseudosphere", "revolution", revolution(lambda t: 1 / np.cosh(t), lambda t: t - np.tanh(t)),
                   graded(0, pi, 12), graded(0.3, 2.0, 10)),
        param_grid("cone", "revolution", revolution(lambda v: 1 + v, lambda v: v), graded(0, pi / 2, 10), graded(0, 2, 10)),
        param_grid("hyperboloid", "revolution", revolution(lambda v: np.sqrt(1 + v * v), lambda v: v),
                   graded(0, pi / 2, 10), graded(-1.5, 1.5, 12)),
        param_grid("paraboloid", "revolution", revolution(lambda v: v, lambda v: v * v), graded(0, pi / 2, 10),
                   graded(0.3, 1.4, 10, 1.0, "geometric")),
        param_grid("molding_ellipse", "molding", molding(2.0, 1.2, lambda v: 0.5 * np.sin(v), lambda v: np.cos(v)),
                   graded(0, pi / 2, 12), graded(-1.2, 1.2, 10)),
        param_grid("cyclide", "cyclide", cyclide(2, 0.8, (0.0, 0.0, 4.0)), graded(0, pi / 2, 10),
                   graded(-pi / 2, pi / 2, 10)),
        # height fields: orthogonal-ish grids, not principal nets (B only)
        param_grid("hf_bump", "heightfield", heightfield(lambda x, y: 0.8 * np.exp(-2 * (x * x + y * y))),
                   graded(-1, 1, 12), graded(-1, 1, 12), kinds=("B",)),
        param_grid("hf_waves", "heightfield", heightfield(lambda x, y: 0.2 * np.sin(3 * x) * np.cos(2 * y)),
                   graded(-1, 1, 12), graded(-1, 1, 12), kinds=("B",)),
        param_grid("hf_saddle", "heightfield", heightfield(lambda x, y: 0.5 * x * y), graded(-1, 1, 12),
                   graded(-1, 1, 12), kinds=("B",)),
        param_grid("hf_ridge", "heightfield", heightfield(lambda x, y: 0.6 / (1 + 4 * x * x) + 0.1 * y),
                   graded(-1, 1, 14), graded(-1, 1, 8), kinds=("B",)),
        param_grid("hf_monkey", "heightfield", heightfield(lambda x, y: 0.3 * (x**3 - 3 * x * y * y)),
                   graded(-1, 1, 12), graded(-1, 1, 12), kinds=("B",)),
        param_grid("hf_bumps", "heightfield", heightfield(
            lambda x, y: 0.25 * np.exp(-6 * ((x - 0.4)**2 + (y + 0.3)**2)) - 0.2 * np.exp(-5 * ((x + 0.5)**2 + (y - 0.4)**2))),
                   graded(-1, 1, 12, 1.0), graded(-1, 1, 12), kinds=("B",)),
        # closed surfaces, through `base`
        tri_design("closed_sphere", "closed", _trimesh(lambda: __import__("trimesh").creation.icosphere(3))),
        tri_design("closed_torus", "closed", _trimesh(lambda: __import__("trimesh").creation.torus(1.0, 0.35, 48, 24))),
        tri_design("closed_ellipsoid", "closed", _trimesh(
            lambda: __import__("trimesh").creation.icosphere(3).apply_scale([1.6, 1.0, 0.7]))),
        tri_design("closed_capsule", "closed", _trimesh(lambda: __import__("trimesh").creation.capsule(height=1.2, radius=0.5))),
        # held out (session 6, not tuned on): a prolate spheroid
        tri_design("closed_spheroid", "closed", _trimesh(
            lambda: __import__("trimesh").creation.icosphere(3).apply_scale([1.0, 1.0, 1.7]))),
        # noisy scans (noise 0.3 % of the size), through `base`
        tri_design("scan_saddle", "scan", _sample_tri(heightfield(lambda x, y: 0.3 * (x * x - 0.6 * y * y)), -1, 1, -1, 1,
                                                      noise=0.003)),
        tri_design("scan_cap", "scan", _sample_tri(revolution(np.cos, np.sin), 0, 2 * pi, 0.5, 1.45, noise=0.003)),
        tri_design("scan_torus", "scan", _sample_tri(torus(2, 1), 0, pi / 2, -pi / 2, pi / 2, noise=0.003)),
        tri_design("scan_enneper", "scan", _sample_tri(enneper, -0.9, 0.9, -0.9, 0.9, noise=0.003)),
        # held out (session 6): a noisy scan of an ellipsoid patch
        tri_design("scan_ellipsoid", "scan", _sample_tri(ellipsoid(4, 2, 1), 1.05, 1.9, 2.1, 3.9, noise=0.003)),
        # CAD parts (cadquery), tessellated, through `base`
        tri_design("cad_loft", "cad", _cadquery(cad_loft)),
        tri_design("cad_sweep", "cad", _cadquery(cad_sweep)),
        tri_design("cad_revolve", "cad", _cadquery(cad_revolve)),
        tri_design("cad_fillet_box", "cad", _cadquery(cad_fillet_box)),
        tri_design("cad_fillet_face", "cad", _cadquery(cad_fillet_face)),
        tri_design("cad_bottle", "cad", _cadquery(cad_bottle)),
        tri_design("cad_bowl", "cad", _cadquery(cad_bowl)),
        freecad_bspline(),
        # held out, added in session 6 after fixing B's collision-only and too-low-box failures (not tuned on,
        # for any kind)
        param_grid("hf_dog_saddle", "heightfield", heightfield(lambda x, y: 0.2 * (x**4 - 6 * x * x * y * y + y**4)),
                   graded(-1, 1, 12), graded(-1, 1, 12), kinds=("B",)),
        tri_design("closed_pill", "closed", _trimesh(lambda: __import__("trimesh").creation.capsule(height=2.0, radius=0.4))),
        tri_design("cad_elbow", "cad", _cadquery(cad_elbow)),
        # held out (session 6): first run after the CB fixes they test were chosen (docs/corpus.md)
        param_grid("ellipsoid_long", "ellipsoid", ellipsoid(5, 3, 1.5), graded(1.55, 2.95, 11), graded(3.05, 4.9, 13)),
        param_grid("rev_goblet", "revolution",
                   revolution(lambda v: 0.9 + 0.35 * np.sin(1.5 * pi * v + 0.3), lambda v: 1.8 * v),
                   graded(0, 2 * pi / 5, 9), graded(-0.6, 0.6, 12)),
        # held out (session 7, branch b-more): added after the edge floor of the net optimisation, not tuned on
        tri_design("cad_lampshade", "cad", _cadquery(cad_lampshade)),
        # held out (session 7): added after CB's settling on the reference (a narrowing revolution, as
        # pseudosphere) and C's collision repair (a sphere tessellated by latitudes, as closed_sphere by
        # an icosphere); first run then, not tuned on
        param_grid("rev_horn", "revolution", revolution(lambda v: 1 / v, lambda v: v), graded(0, pi, 12),
                   graded(1.0, 3.0, 10)),
        tri_design("closed_uvsphere", "closed", _trimesh(lambda: __import__("trimesh").creation.uv_sphere(count=[32, 32]))),
        # held out (session 7): first run after the B-bar orientation floor and base's corner floor
        tri_design("cad_loft_oval", "cad", _cadquery(cad_loft_oval)),
    ]
    return out


QUICK = ("enneper_wide", "torus_inner", "ellipsoid_wide", "rev_bulge", "hf_bump", "scan_saddle", "cad_loft",
         "freecad_bspline")


# ---- checks on the written files ------------------------------------------------------------------
def read_obj(path: Path):
    V, F = [], []
    for line in path.read_text().splitlines():
        if line.startswith("v "):
            V.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("f "):
            F.append([int(x.split("/")[0]) - 1 for x in line.split()[1:]])
    return np.array(V), np.array(F, dtype=np.int64)


def check_written(out: Path, reference) -> dict:
    """Metrics recomputed from M.obj, Mbar.obj, B.obj and report.json's closing pairs."""
    from kirigami_fab.mesh.proximity import as_proximity
    from kirigami_fab.solver.verify import flipped_faces, overlapping_pairs
    from kirigami_fab.tolerances import DEFAULT_TOLERANCES as tol

    M, faces = read_obj(out / "M.obj")
    Mbar, faces_bar = read_obj(out / "Mbar.obj")
    B, _ = read_obj(out / "B.obj")
    report = json.loads((out / "report.json").read_text())
    if not np.array_equal(faces, faces_bar):
        return {"failed": ["M and Mbar faces differ"]}
    Mbar = Mbar[:, :2]
    pairs = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 3]], faces[:, [3, 0]]]), axis=1)
    edges = np.unique(pairs[pairs[:, 0] != pairs[:, 1]], axis=0)
    L = np.linalg.norm(M[edges[:, 1]] - M[edges[:, 0]], axis=1)
    Lbar = np.linalg.norm(Mbar[edges[:, 1]] - Mbar[edges[:, 0]], axis=1)
    mean_edge = float(L[L > 0].mean())
    l_err = float(np.linalg.norm(Lbar - L) / np.linalg.norm(L))
    p = M[faces]
    n = np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1])
    norm = np.linalg.norm(n, axis=1)
    ok = norm > 1e-12 * mean_edge**2
    planarity = np.zeros(len(faces))
    planarity[ok] = np.abs(np.einsum("ij,ij->i", p[ok, 1] - p[ok, 0], n[ok])) / norm[ok] / mean_edge
    closing = np.asarray(report.get("closing_pairs", []), dtype=np.int64).reshape(-1, 2)
    closure = float((np.linalg.norm(M[closing[:, 0]] - M[closing[:, 1]], axis=1) / mean_edge).max()) if len(closing) else 0.0
    ref = as_proximity(reference)
    pr_err = float(ref.closest(B)[1].max() / ref.bbox_diagonal)
    flips = int(flipped_faces(Mbar, faces, tol.zero_area * mean_edge**2).sum())
    overlaps = len(overlapping_pairs(Mbar, faces))
    metrics = report.get("metrics", {})
    collisions = int(metrics.get("colliding_pairs", 0) or 0)
    height_min = metrics.get("box_height_min")
    failed = []
    if not l_err <= tol.l_err:
        failed.append("L-Err")
    if not float(planarity.max()) <= tol.planarity_max:
        failed.append("Pl-Err")
    if not closure <= tol.closure:
        failed.append("closure")
    if not pr_err <= tol.surface_err_max:
        failed.append("Pr-Err")
    if flips:
        failed.append("flips")
    if overlaps:
        failed.append("overlaps")
    if collisions:
        failed.append("collisions")
    if height_min is not None and not height_min > tol.min_box_height:
        failed.append("box height")
    return {"l_err": l_err, "pl_err": float(planarity.max()), "pr_err": pr_err, "closure": closure, "flips": flips,
            "overlaps": overlaps, "collisions": collisions, "failed": failed,
            "report_converged": bool(report.get("converged")), "iterations": report.get("iterations"),
            "diagnosis": (report.get("parameters", {}).get("diagnosis") or {}).get("summary", "")}


# ---- running -------------------------------------------------------------------------------------
def cli(*args, timeout):
    cmd = [sys.executable, "-m", "kirigami_fab.cli.main", *map(str, args)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def last_line(text: str) -> str:
    lines = [s for s in text.strip().splitlines() if s.strip()]
    return lines[-1][:200] if lines else ""


def run_design(design: Design, kinds, workdir: Path, timeout: float, results_file, base_for: bool = True):
    dwork = workdir / design.name
    dwork.mkdir(parents=True, exist_ok=True)
    rows = []
    try:
        kind_of_input, path, reference = design.build(dwork)
    except Exception as exc:    # a design that cannot be built here (missing tool): say so, go on
        for kind in kinds:
            rows.append(dict(design=design.name, family=design.family, kind=kind, status="build error",
                             failed=[f"{type(exc).__name__}: {exc}"[:160]], seconds=0.0))
        return rows
    base_cache = {}
    for kind in kinds:
        start = time.perf_counter()
        row = dict(design=design.name, family=design.family, kind=kind)
        solve_input, reference_args = path, ()
        try:
            if kind_of_input == "tri":
                key = kind if base_for and kind != "B" else "B"
                if key not in base_cache:
                    out_base = dwork / f"B_principal_{key}.obj"
                    extra = ("--for", key) if key != "B" else ()
                    r = cli("base", path, "--field", "principal", "--faces", design.faces, *extra, "--out", out_base,
                            timeout=timeout)
                    base_cache[key] = (r.returncode, last_line(r.stderr) or last_line(r.stdout), out_base)
                code, message, out_base = base_cache[key]
                if code != 0:
                    rows.append({**row, "status": "base error", "failed": [message],
                                 "seconds": time.perf_counter() - start})
                    _emit(rows[-1], results_file)
                    continue
                solve_input = out_base
                reference_args = ("--reference", path)     # as base says to: Pr-Err against the input
            out = dwork / f"out_{kind}"
            shutil.rmtree(out, ignore_errors=True)
            r = cli("solve", solve_input, *reference_args, "--type", kind, "--out", out, "--no-preview",
                    timeout=timeout)
            seconds = time.perf_counter() - start
            if not (out / "M.obj").exists():
                rows.append({**row, "status": "refused" if r.returncode else "no output",
                             "failed": [last_line(r.stderr) or last_line(r.stdout)], "seconds": seconds})
            else:
                check = check_written(out, reference)
                status = "converged" if not check["failed"] else "failed"
                rows.append({**row, **check, "status": status, "seconds": seconds,
                             "message": last_line(r.stdout)})
        except subprocess.TimeoutExpired:
            rows.append({**row, "status": "timeout", "failed": [f"over {timeout:.0f} s"],
                         "seconds": time.perf_counter() - start})
        _emit(rows[-1], results_file)
    return rows


def _emit(row, results_file):
    line = json.dumps(row, default=float)
    if results_file is not None:
        with open(results_file, "a") as f:
            f.write(line + "\n")
    print(f"{row['design']:20s} {row['kind']:3s} {row['status']:10s} {row['seconds']:7.1f} s  "
          + (" ".join(row.get("failed", [])) if row["status"] != "converged" else "")
          + (f"  L {row['l_err']:.1e} Pl {row['pl_err']:.1e} Pr {row['pr_err']:.1e} flips {row['flips']} "
             f"overlaps {row['overlaps']}" if "l_err" in row else ""), flush=True)


def summarise(rows) -> None:
    kinds = sorted({r["kind"] for r in rows}, key=lambda k: ("B", "CB", "C").index(k) if k in ("B", "CB", "C") else 9)
    print(f"\n{'kind':4s} {'runs':>5s} {'converged':>9s} {'rate':>6s}   failure classes (runs)")
    for kind in kinds:
        rs = [r for r in rows if r["kind"] == kind]
        ok = sum(r["status"] == "converged" for r in rs)
        classes: dict = {}
        for r in rs:
            if r["status"] == "converged":
                continue
            key = r["status"] if r["status"] != "failed" else "+".join(r["failed"])
            classes[key] = classes.get(key, 0) + 1
        text = ", ".join(f"{k} ({v})" for k, v in sorted(classes.items(), key=lambda kv: -kv[1]))
        print(f"{kind:4s} {len(rs):5d} {ok:9d} {100 * ok / max(len(rs), 1):5.0f}%   {text}")
    times = [r["seconds"] for r in rows]
    print(f"\ntime per run: median {np.median(times):.1f} s, max {max(times):.1f} s, total {sum(times):.0f} s "
          f"over {len({r['design'] for r in rows})} designs")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help=f"only {', '.join(QUICK)}")
    parser.add_argument("--slice", default=None, help="designs START:STOP (of --list)")
    parser.add_argument("--designs", default=None, help="comma-separated design names")
    parser.add_argument("--kinds", default="B,CB,C")
    parser.add_argument("--timeout", type=float, default=300.0, help="seconds per base or solve call")
    parser.add_argument("--results", default=None, help="append one JSON line per run to this file")
    parser.add_argument("--workdir", default=None, help="keep the inputs and outputs here")
    parser.add_argument("--no-base-for", action="store_true",
                        help="call `base` without --for KIND (versions of kirigami-fab before it had the option)")
    parser.add_argument("--list", action="store_true")
    parser.add_argument("--summarise", nargs="+", default=None, metavar="FILE")
    args = parser.parse_args(argv)
    if args.summarise:
        rows = [json.loads(line) for name in args.summarise for line in Path(name).read_text().splitlines() if line]
        summarise(rows)
        return 0
    chosen = designs()
    if args.list:
        for i, d in enumerate(chosen):
            print(f"{i:3d} {d.name:20s} {d.family:12s} {','.join(d.kinds)}")
        return 0
    if args.quick:
        chosen = [d for d in chosen if d.name in QUICK]
    if args.designs:
        wanted = set(args.designs.split(","))
        chosen = [d for d in chosen if d.name in wanted]
    if args.slice:
        start, _, stop = args.slice.partition(":")
        chosen = chosen[int(start or 0):int(stop) if stop else None]
    wanted_kinds = args.kinds.split(",")
    workdir = Path(args.workdir) if args.workdir else Path(tempfile.mkdtemp(prefix="kirigami-corpus-"))
    rows = []
    for design in chosen:
        rows.extend(run_design(design, [k for k in design.kinds if k in wanted_kinds], workdir, args.timeout,
                               args.results, base_for=not args.no_base_for))
    if rows:
        summarise(rows)
    if not args.workdir:
        shutil.rmtree(workdir, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
