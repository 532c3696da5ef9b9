"""Units and scale: the design in millimetres, solved at a nominal size, and a sanity check.

The solver's residuals are relative, but some of its tolerances (collision depth, merge
distances) are absolute, so a design of 1e10 mm did not converge where the same design at 1 mm
did. :func:`solve_at_nominal_scale` solves a design whose size is outside
:data:`NOMINAL_DIAGONAL_MM` at :data:`SOLVE_DIAGONAL_MM` and scales the result back: the
metrics are relative, so they carry over unchanged.
"""
from __future__ import annotations

import dataclasses
import warnings

import numpy as np

from .errors import DesignError
from .mesh.quadmesh import QuadMesh

#: bounding-box diagonals (mm) solved as they are; designs outside are rescaled for the solve
NOMINAL_DIAGONAL_MM = (1.0, 1e5)
#: the diagonal a design outside that range is solved at
SOLVE_DIAGONAL_MM = 200.0
#: a design smaller or larger than this (mm across) gets a warning that names --units
PLAUSIBLE_EXTENT_MM = (1.0, 1e5)


def scale_design(design, factor: float, reference=None, *, centre=None):
    """(design, reference) with coordinates mapped x -> (x - centre) * factor."""
    centre = np.zeros(3) if centre is None else np.asarray(centre, dtype=np.float64)
    if isinstance(design, QuadMesh):
        vertices = (np.asarray(design.vertices) - centre) * factor
        design = dataclasses.replace(design, vertices=vertices)
    else:
        design = dataclasses.replace(design, size=design.size * factor)
    if reference is not None:
        ref_vertices, triangles = reference
        reference = ((np.asarray(ref_vertices, dtype=np.float64) - centre) * factor, triangles)
    return design, reference


def extent(vertices: np.ndarray) -> float:
    vertices = np.asarray(vertices, dtype=np.float64)
    return float((vertices.max(axis=0) - vertices.min(axis=0)).max()) if len(vertices) else 0.0


def warn_implausible_size(vertices, subject: str) -> None:
    """One warning naming --units when the design is far below or above sheet size."""
    size = extent(vertices)
    low, high = PLAUSIBLE_EXTENT_MM
    if size < low:
        warnings.warn(f"{subject}: the design is {size:.3g} mm across, far below a sheet; if the file is not "
                      "in mm, give --units (cm, m, in)", UserWarning, stacklevel=2)
    elif size > high:
        warnings.warn(f"{subject}: the design is {size:.3g} mm across, far above a sheet; if the file is not "
                      "in mm, give --units (cm, m, in)", UserWarning, stacklevel=2)


def solve_at_nominal_scale(solve, design, kind: str = "B", options=None, **kwargs):
    """``solve(design, kind, options, **kwargs)``.

    Run at SOLVE_DIAGONAL_MM when the design's diagonal is outside NOMINAL_DIAGONAL_MM (the options'
    reference scaled with it); the result is scaled back to the design's size.
    """
    if isinstance(design, QuadMesh):
        vertices = np.asarray(design.vertices, dtype=np.float64)
        centre = 0.5 * (vertices.max(axis=0) + vertices.min(axis=0))
        diagonal = float(np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0)))
    else:
        centre, diagonal = np.zeros(3), float(design.size) * np.sqrt(2.0)
    low, high = NOMINAL_DIAGONAL_MM
    if low <= diagonal <= high:
        return solve(design, kind, options, **kwargs)
    if not diagonal > 0:
        raise DesignError("the design has no extent (all vertices at one point)")
    factor = SOLVE_DIAGONAL_MM / diagonal
    reference = getattr(options, "reference", None)
    scaled, scaled_reference = scale_design(design, factor, reference, centre=centre)
    if options is not None and reference is not None:
        options = dataclasses.replace(options, reference=scaled_reference)
    result = solve(scaled, kind, options, **kwargs)
    back = 1.0 / factor
    base = dataclasses.replace(result.base, vertices=np.asarray(result.base.vertices) * back + centre)
    return dataclasses.replace(result, base=base, M=np.asarray(result.M) * back + centre,
                               B=np.asarray(result.B) * back + centre, Mbar=np.asarray(result.Mbar) * back,
                               Bbar=np.asarray(result.Bbar) * back)
