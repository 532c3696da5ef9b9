"""Catalogue of named designs shared by the tests (small, deterministic)."""
from __future__ import annotations

import numpy as np
import pytest

from kirigami_fab.mesh.quadmesh import QuadMesh
from kirigami_fab.mesh.surfaces import parse_surface
from kirigami_fab.mesh.samples import fan_mesh, flat_grid


def notched(mesh: QuadMesh) -> QuadMesh:
    """``mesh`` (a structured grid) without its last quadrant of faces: a concave corner of valence 3 on its boundary."""
    nu, nv = mesh.grid_shape
    i, j = np.unravel_index(mesh.faces.min(axis=1), mesh.grid_shape)
    keep = ~((i >= (nu - 1) // 2) & (j >= (nv - 1) // 2))
    used = np.unique(mesh.faces[keep])
    index = np.full(mesh.n_vertices, -1)
    index[used] = np.arange(len(used))
    return QuadMesh(np.asarray(mesh.vertices)[used], index[mesh.faces[keep]], name=f"{mesh.name} notched")


DESIGNS = {
    "flat3x3": lambda: flat_grid(3, 3),
    "flat4x4": lambda: flat_grid(4, 4),
    "heightfield6": lambda: parse_surface("heightfield:n=6").base_mesh(),
    "ellipsoid6": lambda: parse_surface("ellipsoid:n=6").base_mesh(),
    # an ellipsoid patch with a concave boundary corner (box, flat, box around it for C with cb_parity 1)
    "ellipsoid6_notched": lambda: notched(parse_surface("ellipsoid:n=6").base_mesh()),
    "fan3": lambda: fan_mesh(3),
    "fan5": lambda: fan_mesh(5),
    "fan6": lambda: fan_mesh(6),
}


@pytest.fixture(params=sorted(DESIGNS))
def design(request) -> QuadMesh:
    return DESIGNS[request.param]()


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
