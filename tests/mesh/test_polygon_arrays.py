"""Edge extraction of polygon surfaces."""
from __future__ import annotations

import numpy as np
import pytest

from kirigami_fab.mesh import sample_surfaces
from kirigami_fab.mesh.polygon_arrays import face_halfedges, unique_edges


@pytest.mark.parametrize("surface", [sample_surfaces.noisy_scan(n=40), sample_surfaces.icosphere(subdivisions=2),
                                     sample_surfaces.closed_torus(n=12, m=6)], ids=["scan", "icosphere", "torus"])
def test_unique_edges_equal_numpy_unique_of_the_rows(surface):
    he = face_halfedges(np.asarray(surface.faces))
    edges, inverse, counts = unique_edges(he)
    ref_edges, ref_inverse, ref_counts = np.unique(np.sort(he, axis=1), axis=0, return_inverse=True, return_counts=True)
    assert np.array_equal(edges, ref_edges) and edges.dtype == ref_edges.dtype
    assert np.array_equal(inverse, ref_inverse.reshape(-1)) and np.array_equal(counts, ref_counts)
