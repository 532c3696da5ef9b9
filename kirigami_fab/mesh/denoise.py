"""The reference surface of a noisy scan: noise removed, shape kept; CAD facets are not noise.

Mean-curvature smoothing shrinks a curved surface. With the shrinkage cancelled to first order
(``keep_shape``) a scanned sphere cap still sank by more than its noise, and base vertices that
follow the smoothed surface ended off the scan by more than the solver's Pr-Err tolerance.
Smoothing the residual again, :data:`SMOOTHING_ORDER` times in all, leaves a shrinkage of order
(t lambda)^4 while the noise removal is nearly the same (docs/decisions.md, the reference of a
noisy scan).

A tessellated CAD part is not noisy, although its facets look rough to
:func:`~kirigami_fab.basemesh.remesh.roughness` (creases between flat facets): most of its interior
edges join two coplanar triangles, which a scan's never do (:func:`is_faceted`).
"""
from __future__ import annotations

import numpy as np

from .trisurface import TriSurface, smooth_surface

#: residual smoothing rounds of the scan reference (2: the first-order shrinkage cancelled only)
SMOOTHING_ORDER = 4
#: a surface whose share of interior edges between coplanar triangles is at least this is a
#: tessellation (CAD facets), not a scan
FACETED_SHARE = 0.25


def coplanar_edge_share(surface: TriSurface) -> float:
    """Share of the interior edges whose two triangles lie in one plane (normals within 1e-9)."""
    ef = np.asarray(surface.edge_faces)
    inner = (ef >= 0).all(axis=1)
    if not inner.any():
        return 0.0
    n = surface.face_normals
    dots = (n[ef[inner, 0]] * n[ef[inner, 1]]).sum(axis=1)
    return float(np.mean(dots > 1.0 - 1e-9))


def is_faceted(surface: TriSurface) -> bool:
    """True for a tessellation made of flat facets (a CAD export), whose roughness is not noise."""
    return coplanar_edge_share(surface) >= FACETED_SHARE


def scan_reference(surface: TriSurface, length: float) -> TriSurface:
    """The noisy ``surface`` smoothed over ``length`` with its shape kept (same faces)."""
    return smooth_surface(surface, length, order=SMOOTHING_ORDER)
