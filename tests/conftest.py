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


def monkey_saddle_grid(n: int = 12, size: float = 200.0) -> QuadMesh:
    """The monkey saddle z = 0.3 (x^3 - 3 x y^2) over [-1, 1]^2 as an n x n grid, ``size`` mm across.

    At the middle of the edge x = 1 the surface bends up towards its boxes: B's boxes of the default
    height are too low there for the LM to make the box sides planar (the corpus's hf_monkey).
    """
    t = np.linspace(-1.0, 1.0, n + 1)
    x, y = np.meshgrid(t, t, indexing="xy")
    points = np.column_stack([x.ravel(), y.ravel(), (0.3 * (x**3 - 3 * x * y * y)).ravel()])
    points *= size / float(np.ptp(points, axis=0).max())
    grid = flat_grid(n, n)
    return QuadMesh(points, grid.faces, grid_shape=grid.grid_shape, name="monkey_saddle", source="monkey saddle grid")


@pytest.fixture
def monkey_saddle() -> QuadMesh:
    return monkey_saddle_grid()
