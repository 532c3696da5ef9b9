"""Helpers of the fabrication tests (imported by module name; tests/ has no packages)."""
from __future__ import annotations

import numpy as np
import shapely

from kirigami_fab.fabrication.operations import Operation


def part_paths(part, *ops):
    return [(op, p, closed) for op, p, closed in part.paths if op in ops]


def cut_lines(paths):
    return [shapely.LinearRing(p) if closed else shapely.LineString(p) for _, p, closed in paths]


def to_local(points, transform):
    """Sheet coordinates -> M-bar coordinates with a part's (2, 3) placement transform."""
    A = np.asarray(transform)
    return (np.asarray(points) - A[:, 2]) @ np.linalg.inv(A[:, :2]).T


THROUGH = (Operation.CUT_OUTER, Operation.CUT_INNER, Operation.HINGE_SLOT)
