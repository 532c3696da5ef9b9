"""Catalogue of named designs shared by the tests (small, deterministic)."""
from __future__ import annotations

import numpy as np
import pytest

from kirigami_fab.mesh.quadmesh import QuadMesh
from kirigami_fab.mesh.surfaces import parse_surface
from kirigami_fab.mesh.samples import fan_mesh, flat_grid


DESIGNS = {
    "flat3x3": lambda: flat_grid(3, 3),
    "flat4x4": lambda: flat_grid(4, 4),
    "heightfield6": lambda: parse_surface("heightfield:n=6").base_mesh(),
    "ellipsoid6": lambda: parse_surface("ellipsoid:n=6").base_mesh(),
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
