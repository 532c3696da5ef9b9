"""Walking a quad mesh: the turning order of a vertex's neighbours and straight mesh lines."""
import numpy as np
import pytest

from kirigami_fab.mesh.samples import principal_star_mesh, star_mesh
from kirigami_fab.mesh.combinatorics import straight_line, vertex_ring
from kirigami_fab.mesh.quadmesh import QuadMesh
from kirigami_fab.mesh.surfaces import parse_surface


def _torus(n: int = 6, m: int = 4) -> QuadMesh:
    """A closed n x m quad grid on a torus (every vertex valence 4, no boundary)."""
    i, j = np.meshgrid(np.arange(n), np.arange(m), indexing="ij")
    u, v = 2 * np.pi * i.ravel() / n, 2 * np.pi * j.ravel() / m
    vertices = np.column_stack([(3 + np.cos(v)) * np.cos(u), (3 + np.cos(v)) * np.sin(u), np.sin(v)])
    index = lambda a, b: (a % n) * m + (b % m)          # noqa: E731
    faces = np.column_stack([index(i, j).ravel(), index(i + 1, j).ravel(), index(i + 1, j + 1).ravel(),
                             index(i, j + 1).ravel()])
    return QuadMesh(vertices, faces)


def _shares_a_face(mesh, v, a, b) -> bool:
    return bool(((mesh.faces == v).any(axis=1) & (mesh.faces == a).any(axis=1) & (mesh.faces == b).any(axis=1)).any())


@pytest.mark.parametrize("mesh,vertex", [(star_mesh(5, 2), 0), (principal_star_mesh(2), 0), (_torus(), 9)])
def test_the_ring_is_every_neighbour_once_each_next_to_the_one_before(mesh, vertex):
    ring = vertex_ring(mesh, vertex)
    assert len(ring) == len(set(ring.tolist())) == mesh.valence[vertex]
    assert all(_shares_a_face(mesh, vertex, a, b) for a, b in zip(ring, np.roll(ring, -1), strict=True))


def test_a_straight_line_on_a_grid_is_a_row_to_the_boundary():
    mesh = parse_surface("ellipsoid:n=4").base_mesh()             # vertex (row, column) = 5 row + column
    line, end = straight_line(mesh, 12, 13)
    assert end == "boundary" and line.tolist() == [12, 13, 14]
    line, end = straight_line(mesh, 2, 7)
    assert end == "boundary" and line.tolist() == [2, 7, 12, 17, 22]
    line, end = straight_line(mesh, 2, 7, stop={12})
    assert end == "stop" and line.tolist() == [2, 7, 12]


def test_a_straight_line_ends_at_an_irregular_vertex_and_on_itself_on_a_torus():
    star = star_mesh(3, 3)
    centre = int(np.flatnonzero(star.valence == 3)[0])
    rim = straight_line(star, centre, int(vertex_ring(star, centre)[0]))[0][-1]
    inward = [straight_line(star, int(rim), int(w)) for w in vertex_ring(star, rim)]
    assert any(end == "irregular" and line[-1] == centre for line, end in inward)
    line, end = straight_line(_torus(), 0, 1)
    assert end == "loop" and len(line) == 4                       # once around the m = 4 circle
