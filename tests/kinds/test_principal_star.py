"""A true principal net with a valence-6 vertex (mesh.samples.principal_star_mesh: Enneper's
surface g = z^2 around its umbilic): it is principal, B and CB converge on it, and C -- which
needs a principal net (paper 3.3.1) -- converges once its unfolding is cut into sheets at the
umbilic (kinds.needs.umbilic_cuts): as one sheet it does not (the xfail below)."""
import warnings

import numpy as np
import pytest

from kirigami_fab import LMOptions, SolveOptions, solve
from kirigami_fab.geometry.gauss_bonnet import hole_angle_excess
from kirigami_fab.mesh.samples import (enneper_z2, principal_star_mesh, principal_star_reference, star_mesh)
from kirigami_fab.mesh.quadmesh import QuadMesh
from kirigami_fab.basemesh.quality import angle_deviation, planarity
from kirigami_fab.mesh.combinatorics import straight_line
from kirigami_fab.solver.correspondence import vertex_pieces
from kirigami_fab.kinds.needs import KindWarning, principal_net_measure, umbilic_cuts
from kirigami_fab.solver.verify import surface_distances
from kirigami_fab.testing import assert_converged

_CACHE: dict = {}


def _solved(kind: str, k: int = 3, **options):
    key = (kind, k, tuple(sorted(options.items())))
    if key not in _CACHE:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            options = SolveOptions.from_settings(reference=principal_star_reference(k), **options)
            result = solve(principal_star_mesh(k), kind, options)
        _CACHE[key] = result, [str(w.message) for w in caught if issubclass(w.category, KindWarning)]
    return _CACHE[key][0]


def _warnings(kind: str, k: int = 3, **options) -> list[str]:
    _solved(kind, k, **options)
    return _CACHE[(kind, k, tuple(sorted(options.items())))][1]


def _centre_hole(r):
    (loop,) = [h for h, v in zip(r.topology.holes, r.topology.hole_base_vertex, strict=True) if v == 0]
    p = r.Mbar[loop]
    return loop, np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1)


def _net(mesh):
    V, F = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    centre = (F == 0).any(axis=1)
    return angle_deviation(V, F), planarity(V, F) / mesh.mean_edge_length, centre


def test_the_centre_has_valence_6_and_every_other_inner_vertex_4():
    m = principal_star_mesh(3)
    inner = ~np.asarray(m.boundary_vertices)
    assert m.valence[0] == 6 and inner[0]
    assert (m.valence[inner][1:] == 4).all() and m.n_faces == 6 * 9


@pytest.mark.parametrize("k", [3, 6])
def test_principal_star_is_orthogonal_with_planar_faces(k):
    angle, plan, centre = _net(principal_star_mesh(k))
    # the faces next to the umbilic keep their shape under refinement (docs/decisions.md, umbilics)
    assert angle[~centre].max() < 1.2 and plan.max() < 1.5e-4
    # the six faces at the centre are kites with ~60 deg there: their midlines are off 90 deg by a
    # fixed 13.1 deg, the reason the principal-net check leaves them out
    assert 12.5 < angle[centre].min() and angle[centre].max() < 13.5
    assert principal_net_measure(principal_star_mesh(k))["principal"] is True


def _w_grid(n: int, turn: float) -> QuadMesh:
    """A valence-4 grid of the same surface on the lines of e^(-i turn) w, w = z^(3/2), off the umbilic."""
    a, b = np.meshgrid(np.linspace(-0.15, 0.15, n + 1), np.linspace(-0.15, 0.15, n + 1), indexing="xy")
    w = 0.3 * (1 + 1j) + np.exp(1j * turn) * (a + 1j * b)
    z = np.abs(w) ** (2 / 3) * np.exp(2j / 3 * np.angle(w))
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="xy")
    q = (j * (n + 1) + i).ravel()
    return QuadMesh(100.0 * enneper_z2(z.ravel()), np.column_stack([q, q + n + 1, q + n + 2, q + 1]))


def test_w_gives_the_curvature_lines_and_the_measures_can_tell():
    # on the lines of w the faces are planar and orthogonal; on the lines of the turned w they are not
    angle, plan, _ = _net(_w_grid(4, 0.0))
    angle_t, plan_t, _ = _net(_w_grid(4, 0.25 * np.pi))
    assert angle.max() < 0.5 and plan.max() < 1e-5
    assert plan_t.max() > 100 * plan.max() and not principal_net_measure(_w_grid(4, 0.5))["principal"]


def test_principal_star_reference_is_the_surface_past_the_patch():
    m = principal_star_mesh(3)
    reference = principal_star_reference(3)
    V = np.asarray(m.vertices)
    size = np.ptp(V[:, 0])
    assert surface_distances(V, reference).max() < 1e-3 * size
    # the rim 5 % further out in |z|, on the surface: on the reference, not past its edge
    t = np.linspace(0.0, 3 * np.pi, 61)
    z = 0.5 * 1.05 * np.exp(2j / 3 * t)
    out = 60.0 / np.linalg.norm(enneper_z2(np.array([0.5]))) * enneper_z2(z)
    assert surface_distances(out, reference).max() < 1e-3 * size
    assert surface_distances(out, (V, m.triangles())).max() > 1e-2 * size


def test_the_principal_check_accepts_it_and_still_rejects_the_dome_star():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = solve(principal_star_mesh(3), "C",
                  SolveOptions(reference=principal_star_reference(3), lm=LMOptions(iterations=1)))
    assert r.parameters["principal_net"]["principal"] is True
    assert not any("principal curvature net" in str(w.message) for w in caught)
    assert principal_net_measure(star_mesh(6, 3))["principal"] is False


# CB's height 0.3 at a valence-6 vertex (KindSpec.umbilic_height; docs/decisions.md, umbilics)
@pytest.mark.parametrize("kind,sides,k", [("B", 12, 3), ("CB", 6, 3), ("B", 12, 5), ("CB", 6, 5)])
def test_b_and_cb_converge_at_the_valence_6_vertex(kind, sides, k):
    r = _solved(kind, k)
    assert_converged(r)
    loop, _ = _centre_hole(r)
    assert len(loop) == sides
    if kind == "CB":                                    # not CB's usual 0.5
        assert r.parameters["height"] == pytest.approx(0.3)


def test_c_centre_hole_is_an_equilateral_hexagon_to_l_err():
    # all six sides are copies of the one vertical edge over the centre (3 boxes sharing it), so they
    # agree to the edge-length error even where the solve has not converged (one sheet: uncut)
    r = _solved("C", umbilic_cuts=False)
    loop, side = _centre_hole(r)
    assert len(loop) == 6
    assert np.ptp(side) <= r.metrics.l_err * r.base.mean_edge_length


def _sectors(k: int, sectors) -> QuadMesh:
    """The faces of principal_star_mesh(k) in the given w-quadrant sectors (each 60 deg around the umbilic)."""
    full = principal_star_mesh(k)
    F = np.asarray(full.faces).reshape(6, k * k, 4)[list(sectors)].reshape(-1, 4)
    used, inv = np.unique(F, return_inverse=True)
    return QuadMesh(np.asarray(full.vertices)[used], inv.reshape(-1, 4))


def test_c_converges_on_half_the_star():
    # three of the six sectors: the same faces at the umbilic (3 of its 6 kites, 16.6 deg from circular),
    # the umbilic on the boundary; C converges with upright boxes
    half = _sectors(3, (0, 1, 2))
    assert (np.asarray(half.faces) == 0).any(axis=1).sum() == 3 and half.boundary_vertices[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = solve(half, "C", SolveOptions(reference=principal_star_reference(3)))
    assert_converged(r)
    assert r.metrics.box_height_min > 0.1


@pytest.mark.parametrize("k", [3, 5])
def test_c_converges_at_the_valence_6_vertex_cut_into_three_sheets(k):
    r = _solved("C", k)
    assert_converged(r)
    # every other straight mesh line from the umbilic to the rim, said in a warning and the report
    lines = r.parameters["umbilic_cuts"]
    assert len(lines) == 3 and all(line[0] == 0 and len(line) == k + 1 for line in lines)
    assert any("does not unfold as one sheet" in w and "vertex 0" in w for w in _warnings("C", k))
    assert np.unique(vertex_pieces(r.topology.faces, len(r.Mbar))).size == 3
    assert "M-bar cut along 3 mesh lines at vertex 0" in r.summary()
    assert "cut along" not in _solved("C", umbilic_cuts=False).summary()
    assert r.parameters["height"] == pytest.approx(0.6)
    # closed in M: the three box tops over the umbilic still share their corner there
    T = r.topology
    tops = np.flatnonzero(T.top_face >= 0)
    over = np.asarray(r.parameters["cut_origin"])[r.base.faces[T.top_face[tops], T.top_corner[tops]]] == 0
    assert over.sum() == 3 and np.ptp(r.M[tops[over]], axis=0).max() <= 1e-6 * r.base.mean_edge_length


def test_umbilic_cuts_are_every_other_straight_line_unless_a_given_cut_touches_the_umbilic():
    star = principal_star_mesh(3)
    lines = umbilic_cuts(star)
    assert all(np.array_equal(line, straight_line(star, 0, int(line[1]))[0]) for line in lines)
    spokes = [int(line[1]) for line in lines]
    # no two of the three chosen lines start along one face: they alternate around the umbilic
    assert not any(((star.faces == a).any(axis=1) & (star.faces == b).any(axis=1)).any()
                   for i, a in enumerate(spokes) for b in spokes[i + 1:])
    assert umbilic_cuts(star, [[0, 1, 2, 3]]) == []
    # a cut along the spoke 4, 5, 6 that stops short of the umbilic: a line from it may end on that cut
    assert len(umbilic_cuts(star, [[4, 5, 6]])) == 3


def test_the_cut_c_has_more_angle_at_the_umbilic_than_one_sheet_could_hold():
    r = _solved("C")
    excess = np.degrees(hole_angle_excess(r))
    on_cut = np.zeros(len(excess), dtype=bool)
    on_cut[[v for line in r.parameters["umbilic_cuts"] for v in line]] = True
    inner = ~np.isnan(excess)
    assert excess[0] > 10.0
    assert np.abs(excess[inner & ~on_cut]).max() < 1e-2


def test_c_keeps_one_sheet_when_asked_and_says_it_did_not_converge():
    r = _solved("C", umbilic_cuts=False)
    assert "umbilic_cuts" not in r.parameters and "cuts" not in r.parameters
    assert not r.converged and any(f.startswith("L-Err") for f in r.failed)
    assert not any("one sheet" in w for w in _warnings("C", umbilic_cuts=False))


@pytest.mark.xfail(strict=True, reason="C as one sheet does not converge at a valence-6 umbilic; whether an upright "
                   "one-sheet C exists there is open (docs/decisions.md, umbilics)")
def test_c_converges_at_the_valence_6_vertex_as_one_sheet():
    r = _solved("C", umbilic_cuts=False)
    assert_converged(r)


def test_c_converges_on_the_generators_principal_net_of_the_monkey_saddle():
    # triangles in, C out: the generator's principal net of the triangulated surface has a
    # valence-6 vertex on the umbilic; C cuts its unfolding there and converges
    from kirigami_fab.basemesh.remesh import generate_base_mesh
    from kirigami_fab.mesh.trisurface import TriSurface

    surface = principal_star_reference(3, refine=10, margin=0.0)
    base = generate_base_mesh(TriSurface(*surface), field="principal", faces=150, singularities="vertices")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = solve(base.mesh, "C", SolveOptions(reference=surface, cuts=list(base.cuts) or None))
    assert_converged(r)
    assert len(r.parameters["umbilic_cuts"]) == 3
