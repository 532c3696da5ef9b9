"""A-posteriori verification: the M-bar overlap check against the overlay of every touching pair."""
import numpy as np
import shapely

from kirigami_fab.solver.verify import overlapping_pairs
from kirigami_fab.testing import flat_box_kirigami


def _overlay_every_pair(Mbar, faces, relative=1e-6):
    polys = shapely.make_valid(shapely.polygons(Mbar[faces]))
    areas = shapely.area(polys)
    index = np.flatnonzero(areas > 0)
    a, b = shapely.STRtree(polys[index]).query(polys[index], predicate="intersects")
    a, b = index[a], index[b]
    a, b = a[a < b], b[a < b]
    shared = shapely.area(shapely.intersection(polys[a], polys[b]))
    bad = shared > relative * np.minimum(areas[a], areas[b])
    return np.column_stack([a[bad], b[bad]])


def test_overlaps_are_the_pairs_the_overlay_finds():
    r = flat_box_kirigami(5, 4, "B")
    rng = np.random.default_rng(2)
    found_any = 0
    for noise in (0.0, 0.05, 0.2):
        Mbar = r.Mbar + noise * 20.0 * rng.standard_normal(r.Mbar.shape)
        expected = _overlay_every_pair(Mbar, r.topology.faces)
        assert overlapping_pairs(Mbar, r.topology.faces).tolist() == expected.tolist()
        found_any += len(expected)
    assert found_any > 0


def test_pairs_told_apart_by_an_edge_line_share_no_area_and_the_overlaps_stay_those_of_the_overlay():
    from kirigami_fab.solver.verify import _separated_by_an_edge_line

    r = flat_box_kirigami(6, 5, "B")
    faces = r.topology.faces
    rng = np.random.default_rng(8)
    told_apart = 0
    for noise in (0.0, 1e-9, 0.02, 0.1, 0.4):          # exact neighbours, rounding-size moves, overlaps, bow-ties
        Mbar = r.Mbar + noise * 20.0 * rng.standard_normal(r.Mbar.shape)
        a, b = np.triu_indices(len(faces), 1)
        apart = _separated_by_an_edge_line(Mbar[faces[a]], Mbar[faces[b]])
        polys = shapely.make_valid(shapely.polygons(Mbar[faces]))
        shared = shapely.area(shapely.intersection(polys[a[apart]], polys[b[apart]]))
        assert (shared <= 1e-12 * shapely.area(polys).max()).all()
        told_apart += int(apart.sum())
        assert overlapping_pairs(Mbar, faces).tolist() == _overlay_every_pair(Mbar, faces).tolist()
    assert told_apart > 0
