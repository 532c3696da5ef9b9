"""Solved kirigami of the further kinds, each computed once per test session (small grids)."""
from __future__ import annotations

import warnings

from kirigami_fab import SolveOptions, solve
from kirigami_fab.mesh.surfaces import parse_surface

_CACHE: dict = {}


def solved(surface: str, kind: str, **options):
    key = (surface, kind, tuple(sorted(options.items())))
    if key not in _CACHE:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            _CACHE[key] = solve(parse_surface(surface), kind, SolveOptions.from_settings(**options))
    return _CACHE[key]

