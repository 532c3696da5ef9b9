"""Fixtures of the base-mesh generator tests: sample surfaces and their (cached) base meshes."""
from __future__ import annotations

import functools

import pytest

from kirigami_fab.mesh import samples

def noisy_cap(noise: float = 0.003, seed: int = 1):
    """A sphere cap (radius 100 mm, half-angle 80 deg) scanned with normal noise of ``noise`` x its size."""
    import numpy as np

    from kirigami_fab.mesh.trisurface import TriSurface

    cap = samples.sphere_cap(radius=100.0, opening_deg=80.0, n=48)
    size = float(np.ptp(cap.vertices, axis=0).max())
    offset = noise * size * np.random.default_rng(seed).standard_normal(cap.n_vertices)
    return TriSurface(cap.vertices + offset[:, None] * cap.vertex_normals, cap.faces, name="noisy_cap",
                      source="sample noisy_cap")


def _tessellated(shape, name: str, source: str):
    """The faces of a cadquery ``shape`` tessellated and split to 1/25 of its size, as a CAD export."""
    import numpy as np

    trimesh = pytest.importorskip("trimesh")
    from kirigami_fab.mesh.trisurface import TriSurface, canonical_order

    V, T, offset = [], [], 0
    for face in shape.vals():
        points, triangles = face.tessellate(0.6, 0.3)
        V.append([(p.x, p.y, p.z) for p in points])
        T.append(np.asarray(triangles) + offset)
        offset += len(points)
    mesh = trimesh.Trimesh(np.concatenate(V), np.concatenate(T), process=True)
    mesh.merge_vertices()
    vertices, faces = canonical_order(mesh.vertices, mesh.faces)      # OpenCASCADE's face order varies by run
    vertices, faces = trimesh.remesh.subdivide_to_size(vertices, faces, np.ptp(vertices, axis=0).max() / 25)
    return TriSurface(vertices, faces, name=name, source=source)


def cad_revolve():
    """A cadquery part of revolution (spline profile)."""
    cq = pytest.importorskip("cadquery")
    profile = (cq.Workplane("XZ").moveTo(0, 0).lineTo(30, 0)
               .spline([(45, 30), (25, 60), (35, 90)], includeCurrent=True).lineTo(0, 90).close())
    return _tessellated(profile.revolve(180, (0, 0, 0), (0, 1, 0)).faces("not(%PLANE)"), "cad_revolve",
                        "cadquery revolve")


def cad_bowl():
    """A quarter of a bowl whose spline wall meets a short flat rim at a crease."""
    cq = pytest.importorskip("cadquery")
    profile = (cq.Workplane("XZ").moveTo(0, 0).lineTo(25, 0)
               .spline([(50, 20), (60, 45)], includeCurrent=True).lineTo(66, 48).lineTo(0, 48).close())
    return _tessellated(profile.revolve(90, (0, 0, 0), (0, 1, 0)).faces("not(%PLANE)"), "cad_bowl", "cadquery bowl")


def cad_loft():
    """The side of a cadquery loft from a square to a circle (a ring, nearly developable)."""
    cq = pytest.importorskip("cadquery")
    loft = cq.Workplane("XY").rect(80, 80).workplane(offset=60).circle(30).loft(combine=True)
    return _tessellated(loft.faces("not(<Z or >Z)"), "cad_loft", "cadquery loft")


SURFACES = {
    "sphere_cap": lambda: samples.sphere_cap(),
    "torus_patch": lambda: samples.torus_patch(),
    "noisy_scan": lambda: samples.noisy_scan(),
    "noisy_cap": noisy_cap,
    "cad_revolve": cad_revolve,
    "cad_bowl": cad_bowl,
    "cad_loft": cad_loft,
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
