"""Quad and triangle meshes: their combinatorics, validation, closest points, ARAP/LSCM and built-in design surfaces."""
from .quadmesh import QuadMesh
from .checks import check_quad_mesh

__all__ = ["QuadMesh", "check_quad_mesh"]
