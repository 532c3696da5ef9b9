"""Base meshes from triangle surfaces: orthogonality, principal-net error, CB-readiness.

Bounds (256 requested quads; measured values in benchmarks/base_mesh_bench.py output):
  every field:        midline angle deviation max <= 0.5 deg, mean <= 0.1 deg
                      Pr-Err (distance to the input / bbox diagonal) <= 5e-3 (1e-2 on the scan)
                      quad count within 10 % of the request; all interior valences 4
  principal, clean:   planarity max <= 5e-3; torus: angle to the exact principal directions
                      mean <= 2 deg, max <= 6 deg; conjugacy (II-based) avg <= 2.5 deg
  principal, scan:    planarity max <= 1e-2; conjugacy against the noise-free shape avg <= 4 deg,
                      p95 <= 10 deg; distance to the noise-free shape <= 3e-3
"""
from __future__ import annotations


import numpy as np
import pytest

from kirigami_fab.geometry.holes import total_hole_area
from kirigami_fab.mesh import samples
from kirigami_fab.mesh.checks import check_quad_mesh
from kirigami_fab.basemesh.quality import Reference, midlines, net_quality, torus_misalignment
from kirigami_fab.kinds import build_topology

NAMES = ("sphere_cap", "torus_patch", "noisy_scan")
FIELDS = ("principal", "arap", "guide")


@pytest.mark.parametrize("field", FIELDS)
@pytest.mark.parametrize("name", NAMES)
def test_orthogonal_and_on_the_surface(make_base, name, field):
    r = make_base(name, field)
    q = r.quality
    check_quad_mesh(r.mesh)
    assert abs(q.n_faces - 256) <= 26
    assert q.angle_dev_max <= 0.5 and q.angle_dev_mean <= 0.1, q.summary()
    assert q.surface_err_max <= (1e-2 if name == "noisy_scan" else 5e-3), q.summary()
    # the optimisation did the work: the lattice mesh was clearly less orthogonal
    assert r.initial_quality.angle_dev_max > 3 * q.angle_dev_max
    # every interior vertex regular (singularities end in cuts), so B and CB both accept it
    assert q.irregular_vertices == 0 and q.odd_valence_vertices == 0
    m = r.mesh.n_faces
    assert build_topology(r.mesh, "B").n_faces == 5 * m
    cb = build_topology(r.mesh, "CB")               # a box on half the faces (checkerboard)
    assert cb.n_faces == m + 4 * len(cb.box_faces) and abs(2 * len(cb.box_faces) - m) <= 0.1 * m


def test_principal_sphere_cap(make_base):
    q = make_base("sphere_cap", "principal").quality
    # umbilic everywhere: conjugacy is undefined, orthogonal + planar is principal
    assert q.conjugacy_coverage < 0.05
    assert q.planarity_max <= 5e-3, q.summary()


def test_principal_torus_patch(make_base):
    r = make_base("torus_patch", "principal")
    q = r.quality
    assert q.planarity_max <= 5e-3, q.summary()
    assert q.conjugacy_coverage > 0.95 and q.conjugacy_avg <= 2.5, q.summary()
    a = torus_misalignment(r.mesh)
    assert a.mean() <= 2.0 and a.max() <= 6.0, (a.mean(), a.max())
    # a guide-field mesh on the same torus is orthogonal but not principal
    g = torus_misalignment(make_base("torus_patch", "guide").mesh)
    assert g.mean() > 3 * a.mean()


def test_principal_noisy_scan(make_base):
    r = make_base("noisy_scan", "principal")
    assert r.denoised > 0 and any("noise" in note for note in r.notes)
    clean = Reference(samples.noisy_scan(noise=0.0, n=100))
    q = net_quality(r.mesh, clean)
    assert q.planarity_max <= 1e-2, q.summary()
    assert q.conjugacy_avg <= 4.0 and q.conjugacy_p95 <= 10.0, q.summary()
    assert q.surface_err_max <= 3e-3, q.summary()


def test_too_curved_surfaces_are_cut():
    """A 150-degree cap (ARAP expansion 6.8 uncut) is cut open until the expansion is below 2.5."""
    from kirigami_fab.mesh.arap import surface_arap
    from kirigami_fab.basemesh.cut import expansion
    from kirigami_fab.basemesh.remesh import generate_base_mesh

    s = samples.sphere_cap(opening_deg=150, n=36)
    assert expansion(s, surface_arap(s)) > 5.0
    r = generate_base_mesh(s, field="principal", faces=200)
    assert r.cut_edges > 0 and r.expansion[1] <= 2.5
    check_quad_mesh(r.mesh)
    assert r.quality.angle_dev_max <= 0.5 and r.quality.irregular_vertices == 0
    flat = generate_base_mesh(samples.sphere_cap(), field="principal", faces=100, iterations=0)
    assert flat.cut_edges == 0 and flat.expansion[1] < 1.5      # a 60-degree cap stays whole


def test_faces_request_is_followed(make_sample):
    from kirigami_fab.basemesh.remesh import generate_base_mesh

    for n in (64, 600):
        r = generate_base_mesh(make_sample("torus_patch"), field="guide", faces=n, iterations=0)
        assert abs(r.mesh.n_faces - n) <= 0.1 * n


def test_guide_direction_is_followed():
    from kirigami_fab.basemesh.remesh import generate_base_mesh

    s = samples.noisy_scan(noise=0.0)
    for guide in ((1.0, 0.0, 0.0), (1.0, 1.0, 0.0)):
        r = generate_base_mesh(s, field="guide", guide=guide, faces=150, iterations=0)
        mu, mv = midlines(np.asarray(r.mesh.vertices), np.asarray(r.mesh.faces))
        g = np.array(guide) / np.linalg.norm(guide)
        best = np.maximum(np.abs(mu @ g) / np.linalg.norm(mu, axis=1), np.abs(mv @ g) / np.linalg.norm(mv, axis=1))
        assert np.degrees(np.arccos(np.median(best))) < 8.0


def test_bad_options_refused(make_sample):
    from kirigami_fab.errors import DesignError
    from kirigami_fab.basemesh.remesh import generate_base_mesh

    s = make_sample("torus_patch")
    with pytest.raises(DesignError, match="unknown field"):
        generate_base_mesh(s, field="curl")
    with pytest.raises(DesignError, match="faces must be"):
        generate_base_mesh(s, faces=2)
    with pytest.raises(DesignError, match="guide vector"):
        generate_base_mesh(s, field="guide", guide=(0, 0, 0))


def test_improve_a_users_quad_mesh():
    """A skewed, off-principal quad mesh on the torus gets orthogonal and principal, on the surface."""
    from kirigami_fab.mesh.quadmesh import QuadMesh
    from kirigami_fab.basemesh.remesh import improve_quad_mesh

    R, r0 = 80.0, 35.0
    n = 14
    s, t = np.meshgrid(np.linspace(0, 1, n + 1), np.linspace(0, 1, n + 1), indexing="xy")
    u = 0.5 * np.pi * s + 0.25 * t          # sheared parameter lines: not orthogonal, not principal
    v = -0.6 * np.pi + 1.2 * np.pi * t + 0.15 * s
    P = np.column_stack([((R + r0 * np.cos(v)) * np.cos(u)).ravel(), ((R + r0 * np.cos(v)) * np.sin(u)).ravel(),
                         (r0 * np.sin(v)).ravel()])
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="xy")
    k = (j * (n + 1) + i).ravel()
    mesh = QuadMesh(P, np.column_stack([k, k + 1, k + n + 2, k + n + 1]), source="user mesh")
    reference = samples.torus_patch(n=80, u_range=(-0.3, 0.5 * np.pi + 0.6), v_range=(-0.8 * np.pi, 0.8 * np.pi))
    before_angle = torus_misalignment(mesh).mean()
    out = improve_quad_mesh(mesh, reference, target="principal", iterations=40)
    assert out.initial_quality.angle_dev_mean > 5.0
    assert out.quality.angle_dev_max <= 0.5 and out.quality.planarity_max <= 5e-3, out.quality.summary()
    assert out.quality.surface_err_max <= 1e-3
    assert torus_misalignment(out.mesh).mean() < 0.5 * before_angle
    np.testing.assert_array_equal(out.mesh.faces, mesh.faces)


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["B", "CB"])
def test_solves_from_generated_base_meshes_converge(kind):
    from kirigami_fab import SolveOptions, solve
    from kirigami_fab.basemesh.remesh import generate_base_mesh

    # the input triangles as the reference surface (it extends past the stepped boundary)
    cases = {"B": (("sphere_cap", "lattice"), ("torus_patch", "lattice"), ("noisy_scan", "lattice")),
             "CB": (("sphere_cap", "rectangle"), ("torus_patch", "lattice"), ("torus_patch", "rectangle"))}[kind]
    for name, boundary in cases:
        s = {"sphere_cap": samples.sphere_cap, "torus_patch": samples.torus_patch,
             "noisy_scan": samples.noisy_scan}[name]()
        r = generate_base_mesh(s, field="principal", faces=144, boundary=boundary)
        res = solve(r.mesh, kind, SolveOptions(reference=(np.asarray(s.vertices), np.asarray(s.faces))))
        assert res.converged, (name, boundary, kind, res.failed)


@pytest.mark.slow
def test_arap_field_gives_smaller_holes_than_a_plain_field():
    """Fig. 14: remeshing along the ARAP principal distortion directions shrinks the holes.

    Plain = the guide field along the surface's main axis (what a generic remesher gives).
    Both totals and totals per covered surface area must be smaller (the lattice meshes cover
    slightly different parts of the patch). Low boxes (height 0.15 of the edge) so the holes
    reflect the distortion rather than the box height (figures: docs/decisions.md, "Closed surfaces
    and seamless base meshes"). The torus patch is anisotropically distorted; on a sphere cap
    (sigma1/sigma2 ~ 1) the directions do not matter."""
    from kirigami_fab import SolveOptions, solve
    from kirigami_fab.basemesh.remesh import generate_base_mesh

    s = samples.torus_patch()
    arap_mesh = generate_base_mesh(s, field="arap", faces=144).mesh
    plain_mesh = generate_base_mesh(s, field="guide", faces=144).mesh
    arap, plain = solve(arap_mesh, "B", SolveOptions(height=0.15)), solve(plain_mesh, "B", SolveOptions(height=0.15))
    assert arap.converged and plain.converged, (arap.failed, plain.failed)
    a, p = total_hole_area(arap), total_hole_area(plain)
    assert a < 0.95 * p, (a, p)
    assert a / arap_mesh.face_areas.sum() < 0.97 * p / plain_mesh.face_areas.sum()


def test_faces_at_a_valence_6_vertex_keep_their_shape():
    # the monkey saddle (Enneper g = z^2) as a triangulated curvature-line grid: the principal net
    # has a valence-6 vertex on its star umbilic, whose faces have ~60 deg corners there; made to have
    # equal diagonals like the others they folded (before and after: docs/decisions.md)
    from kirigami_fab.geometry.gauss_bonnet import corner_angles
    from kirigami_fab.mesh.samples import principal_star_reference
    from kirigami_fab.basemesh.remesh import generate_base_mesh
    from kirigami_fab.mesh.trisurface import TriSurface
    from kirigami_fab.kinds.needs import principal_net_measure

    vertices, triangles = principal_star_reference(3, refine=10, margin=0.0)
    mesh = generate_base_mesh(TriSurface(vertices, triangles), field="principal", faces=150,
                              singularities="vertices").mesh
    inner = ~np.asarray(mesh.boundary_vertices)
    assert sorted(np.asarray(mesh.valence)[inner & (np.asarray(mesh.valence) != 4)]) == [6]
    corners = np.degrees(corner_angles(mesh.vertices, mesh.faces))
    assert corners.min() > 45.0 and corners.max() < 135.0
    assert principal_net_measure(mesh)["principal"]


def test_no_edge_of_a_principal_net_collapses_at_a_crease(make_base):
    # the bowl's wall meets its rim at a crease: planarity and equal diagonals are met there by quads
    # that collapse an edge, and the net optimisation shrank a strip of edges to 0.2 % of the mean
    # edge (slivers on which B's boxes flip, overlap and collide; docs/decisions.md, edge floor)
    mesh = make_base("cad_bowl", "principal", 200).mesh
    V = np.asarray(mesh.vertices)
    lengths = np.linalg.norm(V[mesh.edges[:, 1]] - V[mesh.edges[:, 0]], axis=1)
    assert lengths.min() > 0.1 * mesh.mean_edge_length
    assert net_quality(mesh).planarity_max < 2e-2


def test_edge_floor_jacobian_matches_finite_differences():
    from kirigami_fab.basemesh.optimize_net import NetWeights, _Problem
    from kirigami_fab.basemesh.quality import Reference
    from kirigami_fab.basemesh.remesh import quad_reference

    mesh = samples.flat_grid(3, 3)
    problem = _Problem(mesh, Reference(quad_reference(mesh)), "principal", NetWeights())
    X = np.array(mesh.vertices, dtype=float)
    X[5] += [17.0, 2.0, 1.0]                  # the edge from vertex 5 to 6 shrinks below a quarter
    r, J, names = problem.evaluate(X, 0.0)
    start, stop = next((s, t) for name, s, t in names if name == "edge_floor")
    assert np.count_nonzero(r[start:stop]) >= 1
    J = J.toarray()[start:stop]
    h = 1e-6
    numeric = np.empty_like(J)
    for k in range(X.size):
        dX = np.zeros(X.size)
        dX[k] = h
        plus = problem.evaluate(X + dX.reshape(-1, 3), 0.0, jacobian=False)[0][start:stop]
        minus = problem.evaluate(X - dX.reshape(-1, 3), 0.0, jacobian=False)[0][start:stop]
        numeric[:, k] = (plus - minus) / (2 * h)
    np.testing.assert_allclose(J, numeric, atol=1e-6)


def test_the_corner_floor_keeps_the_net_optimisation_from_crushing_quads(make_sample):
    # equal diagonals and planarity both hold for a quad crushed to a triangle: on the loft's ring the
    # principal net's optimisation shrank edges to 0.00-0.05 of the mean edge and opened corners to
    # 180 deg, and those cells alone made its unfolding expand 2.2x (docs/decisions.md, corner floor)
    from kirigami_fab.basemesh.remesh import generate_base_mesh
    from kirigami_fab.geometry.gauss_bonnet import corner_angles
    from kirigami_fab.solver.auto_cut import AUTO_CUT_EXPANSION, unfolding_expansion

    from kirigami_fab.basemesh.optimize_net import NetWeights

    result = generate_base_mesh(make_sample("cad_loft"), field="principal", faces=200, weights=NetWeights(corner_floor=1.0))
    mesh = result.mesh
    V, F = np.asarray(mesh.vertices), mesh.faces
    edges = np.linalg.norm(V[np.roll(F, -1, axis=1)] - V[F], axis=2)
    assert edges.min() > 0.1 * mesh.mean_edge_length
    corners = np.degrees(corner_angles(mesh.vertices, mesh.faces))
    assert corners.min() > 10.0 and corners.max() < 170.0
    assert unfolding_expansion(mesh, list(result.cuts)).expansion < AUTO_CUT_EXPANSION
