"""Kerf compensation: the beam centre runs kerf/2 outside the material.

The laser removes a band of width ``kerf`` centred on its path. To keep the material exactly
as drawn, the path is the boundary of the material dilated by kerf/2: outlines move outward
and holes inward by kerf/2 (shapely's buffer, round joins). Round joins are what a round beam
of radius kerf/2 traces around a convex corner, so every point of the written path is at
exactly kerf/2 from the drawn boundary, and straight edges keep their lengths.

Open cuts (perforation slits, single-line hinge cuts) are not offset sideways; a perforation
slit is shortened by kerf/2 at each end so the slit burnt into the sheet has its drawn length.
"""
from __future__ import annotations

import numpy as np
import shapely

#: segments per quarter circle on offset corners (chord error kerf/2 * (1 - cos(pi/8)))
QUAD_SEGS = 4


def dilate(geom, kerf: float):
    """The region whose boundary the beam centre follows (``geom`` if kerf is 0)."""
    if kerf <= 0:
        return geom
    return shapely.buffer(geom, kerf / 2.0, quad_segs=QUAD_SEGS, join_style="round")


def swallowed_edges(segments: np.ndarray, dilated, kerf: float) -> np.ndarray:
    """(m,) bool: drawn cut segments (m, 2, 2) whose cut the dilation closed up.

    A slit narrower than the kerf between two boundary edges disappears when the material is
    dilated; such segments must be cut as single lines instead, or the faces stay joined.
    """
    if kerf <= 0 or len(segments) == 0:
        return np.zeros(len(segments), dtype=bool)
    mid = shapely.points(segments.mean(axis=1))
    boundary = shapely.boundary(dilated)
    shapely.prepare(boundary)     # indexed distance: one query per point, not a scan of the boundary
    shapely.prepare(dilated)
    # a surviving cut's midpoint is kerf/2 from the dilated boundary
    near = shapely.dwithin(boundary, mid, 0.75 * kerf)
    inside = shapely.contains(dilated, mid)
    return inside & ~near


