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


@pytest.fixture(scope="session")
def named_design():
    """A design of the catalogue by name (a test module cannot import this conftest: other test
    folders have a conftest of their own)."""
    return lambda name: DESIGNS[name]()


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
