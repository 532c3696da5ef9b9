"""A true principal net with a valence-6 vertex (geometry.meshes.principal_star_mesh: Enneper's
surface g = z^2 around its umbilic): it is principal, B and CB converge on it, and C -- which
needs a principal net (paper 3.3.1) -- still does not (see the xfail below)."""
import warnings

import numpy as np
import pytest

from kirigami_fab import solve
from kirigami_fab.geometry.meshes import (enneper_z2, principal_star_mesh, principal_star_reference, star_mesh)
from kirigami_fab.mesh.quadmesh import QuadMesh
from kirigami_fab.mesh.quality import angle_deviation, planarity
from kirigami_fab.solver.kinds import KindWarning, principal_net_measure
from kirigami_fab.solver.verify import surface_distances

_CACHE: dict = {}


def _solved(kind: str):
    if kind not in _CACHE:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            _CACHE[kind] = solve(principal_star_mesh(3), kind, reference=principal_star_reference(3))
    return _CACHE[kind]


def _centre_hole(r):
    (loop,) = [h for h, v in zip(r.topology.holes, r.topology.hole_base_vertex) if v == 0]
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
    # measured: k = 3: 0.93 deg, 8.6e-5; k = 6: 0.99 deg, 4.1e-5 (the faces next to the umbilic
    # keep their shape under refinement, the curvature-line parametrisation being singular there)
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
    with warnings.catch_warnings():
        warnings.simplefilter("error", KindWarning)
        r = solve(principal_star_mesh(3), "C", reference=principal_star_reference(3), iterations=1)
    assert r.parameters["principal_net"]["principal"] is True
    assert principal_net_measure(star_mesh(6, 3))["principal"] is False


@pytest.mark.parametrize("kind,sides", [("B", 12), ("CB", 6)])
def test_b_and_cb_converge_at_the_valence_6_vertex(kind, sides):
    r = _solved(kind)
    m = r.metrics
    assert r.converged, r.failed
    assert m.l_err <= 1e-5 and m.planarity_max <= 1e-3
    assert m.flipped_faces == 0 and m.overlapping_pairs == 0 and m.colliding_pairs == 0
    loop, _ = _centre_hole(r)
    assert len(loop) == sides


def test_c_centre_hole_is_an_equilateral_hexagon_to_l_err():
    # all six sides are copies of the one vertical edge over the centre (3 boxes sharing it), so they
    # agree to the edge-length error even where the solve has not converged
    r = _solved("C")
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
    # the umbilic on the boundary; C converges with upright boxes (measured L-Err 2.6e-6, heights >= 0.30)
    half = _sectors(3, (0, 1, 2))
    assert (np.asarray(half.faces) == 0).any(axis=1).sum() == 3 and half.boundary_vertices[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = solve(half, "C", reference=principal_star_reference(3))
    m = r.metrics
    assert r.converged, r.failed
    assert m.l_err <= 1e-5 and m.flipped_faces == 0 and m.overlapping_pairs == 0 and m.box_height_min > 0.1


@pytest.mark.xfail(strict=True, reason="C stalls at L-Err ~3e-3 on the valence-6 principal net (measured k = 3..6, "
                   "reach 0.3..0.5, height 0.3..1, 1500 iterations) while a valence-4 grid of the same surface "
                   "and half the star converge. Not the shared edge over the centre: with the centre's top "
                   "corners left unmerged (a CB node there) it still stalls (2.9e-3); on 3 / 4 / 5 / 6 sectors "
                   "L-Err is 2.6e-6 / 2.7e-4 / 2.0e-3 / 3.3e-3 and the lowest box height 0.30 / 0.06 / 0.05 / 0.04. "
                   "Isometry + planarity alone (no guards) reach |r| 3e-7 from the stall, but with 8 of 27 boxes "
                   "upside down and 63 flipped faces; open")
def test_c_converges_at_the_valence_6_vertex():
    r = _solved("C")
    m = r.metrics
    assert r.converged, r.failed
    assert m.l_err <= 1e-5 and m.planarity_max <= 1e-3
