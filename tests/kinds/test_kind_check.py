"""The layout ``base --for CB|C`` keeps for a closed surface: one chart with open slits when it serves the kind."""
from __future__ import annotations

import numpy as np
import trimesh

from kirigami_fab.basemesh.remesh import BaseMeshOptions
from kirigami_fab.kinds.kind_check import base_mesh_for_kind, kind_problem
from kirigami_fab.mesh.trisurface import TriSurface


def test_closed_ellipsoid_gets_one_chart_although_its_largest_planarity_error_is_the_larger():
    # an ellipsoid as the corpus's closed_ellipsoid: its seamed mesh has the smaller largest planarity error
    # (here 1.8e-4 against 8.0e-4), which kept it before. On the corpus's closed surfaces and handles CB
    # converged on the one-chart meshes of 9 of 9, on the seamed ones of 5 (docs/decisions.md)
    m = trimesh.creation.icosphere(3).apply_scale([1.6, 1.0, 0.7])
    V = np.asarray(m.vertices)
    V = (V - V.mean(axis=0)) * 200.0 / np.ptp(V, axis=0).max()
    result = base_mesh_for_kind(TriSurface(V, np.asarray(m.faces)), BaseMeshOptions(field="principal", faces=200),
                                "CB")
    assert (result.options.seams, result.options.singularities) == ("open", "slits")
    assert not result.cuts                                  # no seams to close in M
    assert kind_problem(result.mesh, result.cuts, "CB") is None
    assert result.quality.irregular_vertices == 0
    assert any("seams open" in note for note in result.notes)
