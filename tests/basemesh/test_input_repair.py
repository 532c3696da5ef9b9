"""Repairs `base` makes on what people bring: collapsed triangles, non-manifold vertices, debris, slivers."""
from __future__ import annotations

import numpy as np
import pytest

from kirigami_fab.errors import DesignError
from kirigami_fab.basemesh.remesh import generate_base_mesh
from kirigami_fab.mesh.repair import repair_triangles, split_long_edges, split_nonmanifold_vertices
from kirigami_fab.mesh.trisurface import TriSurface, check_tri_surface
from kirigami_fab.mesh.validate import nonmanifold_vertex


def grid(n: int = 8, size: float = 100.0, bend: float = 0.004):
    """(vertices, triangles) of an n x n square grid on a gentle dome, two triangles per cell."""
    s = np.linspace(-size / 2, size / 2, n + 1)
    x, y = np.meshgrid(s, s, indexing="xy")
    V = np.column_stack([x.ravel(), y.ravel(), bend * (x.ravel() ** 2 + y.ravel() ** 2)])
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="xy")
    k = (j * (n + 1) + i).ravel()
    cells = np.column_stack([k, k + 1, k + n + 2, k + n + 1])
    return V, np.concatenate([cells[:, [0, 1, 2]], cells[:, [0, 2, 3]]]), cells


def pinched_grid(n: int = 8):
    """The grid without the two cells NE and SW of its centre vertex: the centre is non-manifold (two fans
    meeting only there) while the surface stays one piece."""
    V, _, cells = grid(n)
    centre = (n // 2) * (n + 1) + n // 2
    ne = np.flatnonzero(cells[:, 0] == centre)
    sw = np.flatnonzero(cells[:, 2] == centre)
    keep = np.setdiff1d(np.arange(len(cells)), np.r_[ne, sw])
    cells = cells[keep]
    return V, np.concatenate([cells[:, [0, 1, 2]], cells[:, [0, 2, 3]]]), centre


def test_a_non_manifold_vertex_is_split_into_one_vertex_per_fan():
    V, T, centre = pinched_grid()
    surface = TriSurface(V, T)
    assert nonmanifold_vertex(surface) == centre
    with pytest.raises(DesignError, match="non-manifold"):
        check_tri_surface(surface)
    split, vertices = split_nonmanifold_vertices(surface)
    assert vertices.tolist() == [centre]
    assert split.n_vertices == surface.n_vertices + 1 and split.n_faces == surface.n_faces
    assert nonmanifold_vertex(split) == -1
    np.testing.assert_array_equal(split.vertices[-1], V[centre])
    np.testing.assert_array_equal(split.vertices[split.faces], V[T])      # the same triangles in space
    check_tri_surface(split)


def test_repairs_are_said_in_notes_and_the_rest_refused():
    V, T, _ = pinched_grid()
    collapsed = np.array([[3, 3, 4]])
    surface, notes = repair_triangles(V, np.concatenate([T, collapsed]), source="pinched.obj")
    assert surface.n_faces == len(T) and surface.n_components == 1
    assert any("collapsed triangle" in n and f"face {len(T)}" in n for n in notes)
    assert any("split 1 non-manifold vertex" in n for n in notes)
    # three triangles on one edge have no obvious repair: refused, naming the input face
    V2, T2, _ = grid(4)
    extra = np.array([[T2[0, 0], T2[0, 2], len(V2)]])        # a fin on the inner diagonal of cell 0
    with pytest.raises(DesignError, match="non-manifold"):
        repair_triangles(np.vstack([V2, [[0.0, 0.0, 50.0]]]), np.concatenate([T2, extra]), source="fin.obj")


def test_small_debris_is_dropped_and_equal_pieces_refused():
    V, T, _ = grid(8)
    crumb = np.array([[500.0, 0, 0], [501.0, 0, 0], [500.0, 1.0, 0]])
    surface, notes = repair_triangles(np.vstack([V, crumb]), np.concatenate([T, [[len(V), len(V) + 1, len(V) + 2]]]))
    assert surface.n_faces == len(T) and any("small separate piece" in n for n in notes)
    twin = V + [500.0, 0, 0]
    both, _ = repair_triangles(np.vstack([V, twin]), np.concatenate([T, T + len(V)]), source="two.obj")
    with pytest.raises(DesignError, match=r"2 separate pieces \(50 %, 50 % of the area\)"):
        generate_base_mesh(both, faces=40)


def test_base_mesh_on_a_pinched_surface():
    V, T, _ = pinched_grid(12)
    surface, _ = repair_triangles(V, T)
    result = generate_base_mesh(surface, faces=60)
    assert result.mesh.n_faces >= 40 and result.quality.surface_err_max < 1e-3


def test_capsule_with_slivers_gets_a_closed_base_mesh():
    """trimesh's capsule: its cylinder is triangles the full height of the part (8 x the quad edge).

    The seamless lattice found no quad in them ("only 0 quads could be extracted").
    """
    trimesh = pytest.importorskip("trimesh")
    m = trimesh.creation.capsule(height=120.0, radius=50.0)
    surface = TriSurface(np.asarray(m.vertices), np.asarray(m.faces), source="capsule")
    result = generate_base_mesh(surface, faces=200)
    assert abs(result.mesh.n_faces - 200) <= 30
    quads = TriSurface(result.mesh.vertices, result.mesh.triangles())
    assert quads.area > 0.85 * surface.area          # it covers the capsule (but for the slits; 0.92 measured)
    assert result.cuts                                             # opened for the unfolding
    assert any("split" in n for n in result.notes)
    assert result.quality.surface_err_max < 1e-3


def test_split_long_edges_keeps_the_geometry():
    V, T, _ = grid(2, size=100.0, bend=0.0)
    surface = TriSurface(V, T)
    fine = split_long_edges(surface, 20.0)
    e = fine.edges
    assert np.linalg.norm(fine.vertices[e[:, 0]] - fine.vertices[e[:, 1]], axis=1).max() <= 20.0
    assert fine.area == pytest.approx(surface.area) and np.allclose(fine.vertices[:, 2], 0.0)
    assert split_long_edges(fine, 20.0) is fine
