"""Solved kirigami of the further kinds, each computed once per test session (small grids)."""
from __future__ import annotations

import warnings

import numpy as np

from kirigami_fab import SolveOptions, solve
from kirigami_fab.mesh.surfaces import parse_surface
from kirigami_fab.topology.model import TOP

_CACHE: dict = {}


def top_rigidity_error(result) -> float:
    """Largest change, over the box tops, of a distance between two of its corners from M-bar to M / mean edge."""
    tops = result.topology.faces[result.topology.face_kind == TOP]
    flat = np.column_stack([result.Mbar, np.zeros(len(result.Mbar))])
    pairs = np.array([(0, 1), (1, 2), (2, 3), (3, 0), (0, 2), (1, 3)])

    def distances(points):
        return np.linalg.norm(points[tops[:, pairs[:, 0]]] - points[tops[:, pairs[:, 1]]], axis=2)
    return float(np.abs(distances(result.M) - distances(flat)).max() / result.base.mean_edge_length)


def solved(surface: str, kind: str, **options):
    key = (surface, kind, tuple(sorted(options.items())))
    if key not in _CACHE:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            _CACHE[key] = solve(parse_surface(surface), kind, SolveOptions.from_settings(**options))
    return _CACHE[key]

