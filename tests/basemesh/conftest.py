"""Fixtures of the base-mesh generator tests: sample surfaces and their (cached) base meshes."""
from __future__ import annotations

import functools

import pytest

from kirigami_fab.mesh import samples

SURFACES = {
    "sphere_cap": lambda: samples.sphere_cap(),
    "torus_patch": lambda: samples.torus_patch(),
    "noisy_scan": lambda: samples.noisy_scan(),
}


@functools.lru_cache(maxsize=None)
def sample(name: str):
    return SURFACES[name]()


@functools.lru_cache(maxsize=None)
def base_mesh(name: str, field: str, faces: int = 256):
    from kirigami_fab.basemesh.remesh import generate_base_mesh

    return generate_base_mesh(sample(name), field=field, faces=faces)


@pytest.fixture(scope="session")
def make_base():
    return base_mesh


@pytest.fixture(scope="session")
def make_sample():
    return sample
