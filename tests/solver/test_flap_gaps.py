"""The flap-gap energy of gsupport measures on which side of the neighbouring flap a free foot is."""
import numpy as np

from kirigami_fab.mesh.quadmesh import QuadMesh
from kirigami_fab.solver.energies.flap_gaps import flap_corners, flap_gap_block
from kirigami_fab.solver.unknowns import Unknowns
from kirigami_fab.kinds import build_topology
from kirigami_fab.topology.model import SIDE


def _one_box(shift):
    """A unit gsupport box of height 1 over the unit square, the foot of side 0 at corner 0 moved by shift."""
    base = QuadMesh(np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]), np.array([[0, 1, 2, 3]]))
    t = build_topology(base, "gsupport")
    M = np.zeros((t.n_vertices, 3))
    feet = t.base_vertex >= 0
    M[feet] = np.asarray(base.vertices)[t.base_vertex[feet]]
    tops = t.top_face >= 0
    M[tops] = np.asarray(base.vertices)[base.faces[0, t.top_corner[tops]]] + [0, 0, 1]
    side0 = np.flatnonzero((t.face_kind == SIDE) & (t.face_base_edge >= 0))[0]
    M[t.faces[side0, 0]] += shift
    return base, t, M


def test_gap_is_the_distance_of_the_foot_into_the_box():
    for d in (0.3, -0.2):
        base, t, M = _one_box([d, 0.0, 0.0])            # side 0 runs along +x: its foot slides along it
        classes = t.closing_classes
        assert len(np.unique(classes)) == t.n_vertices    # nothing is closed in a single box
        rows, apex = flap_corners(t, classes)
        block = flap_gap_block(Unknowns((("M", t.n_vertices, 3),)), rows, apex, 1.0, margin=10.0)
        g = block.evaluate(M.ravel()).r + 10.0          # every row active: r = g - margin
        moved = rows[:, 0] == t.faces[np.flatnonzero(t.face_kind == SIDE)[0], 0]
        # the moved foot is d inside (d > 0) or outside (d < 0) the plane x = 0 of the side over edge 3
        np.testing.assert_allclose(g[moved], d, atol=1e-12)
        np.testing.assert_allclose(g[~moved], 0.0, atol=1e-12)   # the other feet stand at the corners
