"""Built-in design surfaces: analytic principal curvature nets and a plain height field.

``--surface NAME[:key=value,...]``, e.g. ``enneper:n=16,size=200``. ``n`` (or ``nu``, ``nv``)
is the number of faces per direction, ``size`` the largest bounding-box extent in mm and
``u0, u1, v0, v1`` the parameter domain (default: the surface's own).
Each surface's function gives its parametrisation.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from functools import cached_property
from typing import Callable

import numpy as np

from ..errors import DesignError
from .quadmesh import QuadMesh


def _enneper(u, v, p):
    return np.stack([u - u**3 / 3 + u * v**2, v - v**3 / 3 + u**2 * v, u**2 - v**2], axis=-1)


def _revolution(u, v, p):
    r = 1.0 + p["bulge"] * np.cos(np.pi * v)
    return np.stack([r * np.cos(u), r * np.sin(u), 1.2 * v], axis=-1)


def _torus(u, v, p):
    R, r = p["R"], p["r"]
    return np.stack([(R + r * np.cos(v)) * np.cos(u), (R + r * np.cos(v)) * np.sin(u), r * np.sin(v)], axis=-1)


def _ellipsoid(u, v, p):
    a, b, c = p["a"], p["b"], p["c"]
    x = np.sqrt(a * (a - u) * (a - v) / ((a - b) * (a - c)))
    y = np.sqrt(b * (b - u) * (b - v) / ((b - a) * (b - c)))
    z = np.sqrt(c * (c - u) * (c - v) / ((c - a) * (c - b)))
    return np.stack([x, y, z], axis=-1)


def _heightfield(u, v, p):
    return np.stack([u, v, p["amplitude"] * np.sin(np.pi * u) * np.cos(0.5 * np.pi * v) + 0.15 * u * v], axis=-1)


def _enneper_K(u, v, p):
    return -4.0 / (1 + u**2 + v**2) ** 4


def _torus_K(u, v, p):
    R, r = p["R"], p["r"]
    return np.cos(v) / (r * (R + r * np.cos(v)))


def _ellipsoid_K(u, v, p):
    return p["a"] * p["b"] * p["c"] / (u * v) ** 2


def _revolution_K(u, v, p):
    # x = (r(v) cos u, r(v) sin u, k v): K = -r'' k^2 / (r (r'^2 + k^2)^2)
    k, b = 1.2, p["bulge"]
    r = 1.0 + b * np.cos(np.pi * v)
    r1 = -b * np.pi * np.sin(np.pi * v)
    r2 = -b * np.pi**2 * np.cos(np.pi * v)
    return -r2 * k**2 / (r * (r1**2 + k**2) ** 2)


@dataclass(frozen=True)
class SurfaceSpec:
    evaluate: Callable
    domain: tuple[float, float, float, float]   # u0, u1, v0, v1
    defaults: dict
    principal: bool
    gauss_curvature: Callable | None
    description: str
    valid: tuple[float, float, float, float] = (-np.inf, np.inf, -np.inf, np.inf)  # where the formula holds


SURFACES: dict[str, SurfaceSpec] = {
    "enneper": SurfaceSpec(_enneper, (-0.6, 0.6, -0.6, 0.6), {}, True, _enneper_K,
                           "Enneper's minimal surface in its isothermic curvature-line parameters"),
    "revolution": SurfaceSpec(_revolution, (-0.5 * np.pi, 0.5 * np.pi, -1.0, 1.0), {"bulge": 0.3}, True, _revolution_K,
                              "a surface of revolution (meridians and parallels)"),
    "torus": SurfaceSpec(_torus, (0.0, 0.5 * np.pi, -0.5 * np.pi, 0.5 * np.pi), {"R": 2.0, "r": 1.0}, True, _torus_K,
                         "a torus patch, outer (K > 0) and inner (K < 0) parts"),
    "ellipsoid": SurfaceSpec(_ellipsoid, (1.08, 1.85, 2.2, 3.85), {"a": 4.0, "b": 2.0, "c": 1.0}, True, _ellipsoid_K,
                             "an ellipsoid patch in confocal (curvature-line) coordinates",
                             (1.0, 2.0, 2.0, 4.0)),
    "heightfield": SurfaceSpec(_heightfield, (-1.0, 1.0, -1.0, 1.0), {"amplitude": 0.25}, False, None,
                               "a plain height-field grid (orthogonal-ish, not principal)"),
}
DEFAULT_SURFACE = "enneper"


@dataclass(frozen=True, eq=False)
class DesignSurface:
    """An analytic surface sampled on an (nu x nv)-face grid, scaled to ``size`` mm."""

    name: str
    nu: int = 16
    nv: int = 16
    size: float = 200.0
    params: dict = field(default_factory=dict)
    domain: tuple[float, float, float, float] | None = None   # (u0, u1, v0, v1); None: the surface's own

    @cached_property
    def parameter_domain(self) -> tuple[float, float, float, float]:
        return tuple(self.domain) if self.domain is not None else self.spec.domain

    @cached_property
    def spec(self) -> SurfaceSpec:
        return SURFACES[self.name]

    @cached_property
    def _all_params(self) -> dict:
        return {**self.spec.defaults, **self.params}

    @cached_property
    def scale(self) -> float:
        p = self.points(*self._grid(8 * self.nu, 8 * self.nv), scaled=False)
        extent = (p.reshape(-1, 3).max(axis=0) - p.reshape(-1, 3).min(axis=0)).max()
        return self.size / extent

    def _grid(self, nu, nv):
        u0, u1, v0, v1 = self.parameter_domain
        return np.meshgrid(np.linspace(u0, u1, nu + 1), np.linspace(v0, v1, nv + 1), indexing="xy")

    def points(self, u, v, scaled: bool = True) -> np.ndarray:
        p = self.spec.evaluate(np.asarray(u, float), np.asarray(v, float), self._all_params)
        return p * self.scale if scaled else p

    def gauss_curvature(self, u, v) -> np.ndarray:
        """Exact K (1/mm^2) at parameters (u, v), for surfaces that know it."""
        if self.spec.gauss_curvature is None:
            raise DesignError(f"surface {self.name!r} has no closed-form Gauss curvature")
        return self.spec.gauss_curvature(np.asarray(u, float), np.asarray(v, float), self._all_params) / self.scale**2

    def grid_mesh(self, nu: int, nv: int) -> QuadMesh:
        u, v = self._grid(nu, nv)
        vertices = self.points(u, v).reshape(-1, 3)
        i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="xy")
        k = (j * (nu + 1) + i).ravel()
        faces = np.column_stack([k, k + 1, k + nu + 2, k + nu + 1])
        return QuadMesh(vertices, faces, grid_shape=(nv + 1, nu + 1), name=self.name, source=f"surface {self.name}")

    def base_mesh(self) -> QuadMesh:
        """The base mesh B: the parameter grid, faces oriented with normal f_u x f_v."""
        return self.grid_mesh(self.nu, self.nv)

    def reference_triangles(self, refine: int = 6, margin: float = 0.1):
        """(vertices, triangles) of a fine triangulation of the smooth surface, used as reference.

        The parameter domain is extended by ``margin`` on every side (clipped where the formula
        stops being defined), so vertices near the boundary are measured against the surface
        itself, not against the edge of the sampled patch.
        """
        u0, u1, v0, v1 = self.parameter_domain
        du, dv = margin * (u1 - u0), margin * (v1 - v0)
        lo_u, hi_u, lo_v, hi_v = self.spec.valid
        uu = np.linspace(max(u0 - du, lo_u), min(u1 + du, hi_u), int(self.nu * refine * (1 + 2 * margin)) + 1)
        vv = np.linspace(max(v0 - dv, lo_v), min(v1 + dv, hi_v), int(self.nv * refine * (1 + 2 * margin)) + 1)
        u, v = np.meshgrid(uu, vv, indexing="xy")
        vertices = self.points(u, v).reshape(-1, 3)
        nu, nv = len(uu) - 1, len(vv) - 1
        i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="xy")
        k = (j * (nu + 1) + i).ravel()
        quads = np.column_stack([k, k + 1, k + nu + 2, k + nu + 1])
        return vertices, np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])

    def parameters(self) -> tuple[np.ndarray, np.ndarray]:
        """(u, v) of the base mesh vertices, each (n,)."""
        u, v = self._grid(self.nu, self.nv)
        return u.ravel(), v.ravel()


#: bounds of the ``NAME:key=value`` options
SURFACE_MAX_FACES = 2000
SURFACE_SIZE_RANGE = (1e-3, 1e9)          # mm
SURFACE_PARAMETER_LIMIT = 1e6
_NUMBER = re.compile(r"[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?")


def _option_number(key: str, value: str) -> float:
    """A finite decimal number (no nan, inf, underscores or hex), else DesignError naming the option."""
    text = value.strip()
    if not _NUMBER.fullmatch(text):
        raise DesignError(f"surface option {key}: {text[:40]!r} is not a finite number")
    number = float(text)
    if not math.isfinite(number):
        raise DesignError(f"surface option {key}: {text[:40]!r} is out of range")
    return number


def parse_surface(text: str) -> DesignSurface:
    """Parse ``NAME[:key=value,...]`` (keys: n, nu, nv, size, and the surface's own)."""
    name, _, rest = text.partition(":")
    name = name.strip().lower()
    if name not in SURFACES:
        raise DesignError(f"unknown surface {name!r}; built-in surfaces are {', '.join(SURFACES)}")
    kwargs: dict = {"name": name}
    params: dict = {}
    domain: dict = {}
    given: set = set()
    for item in filter(None, (s.strip() for s in rest.split(","))):
        key, eq, value = item.partition("=")
        if not eq:
            raise DesignError(f"surface option {item!r} must be key=value")
        key = key.strip()
        if key in given or (key in ("nu", "nv") and "n" in given) or (key == "n" and given & {"nu", "nv"}):
            raise DesignError(f"surface option {key} is given twice in {text!r}")
        given.add(key)
        number = _option_number(key, value)
        if key in ("n", "nu", "nv"):
            if number != int(number) or not 1 <= number <= SURFACE_MAX_FACES:
                raise DesignError(f"surface option {key}={value.strip()}: expected a whole number of faces "
                                  f"from 1 to {SURFACE_MAX_FACES}")
            if key == "n":
                kwargs["nu"] = kwargs["nv"] = int(number)
            else:
                kwargs[key] = int(number)
        elif key == "size":
            if not SURFACE_SIZE_RANGE[0] <= number <= SURFACE_SIZE_RANGE[1]:
                raise DesignError(f"surface option size={value.strip()}: must be from {SURFACE_SIZE_RANGE[0]:g} "
                                  f"to {SURFACE_SIZE_RANGE[1]:g} (mm)")
            kwargs["size"] = number
        elif key in ("u0", "u1", "v0", "v1"):
            domain[key] = number
        elif key in SURFACES[name].defaults:
            if abs(number) > SURFACE_PARAMETER_LIMIT:
                raise DesignError(f"surface option {key}={value.strip()}: must be from {-SURFACE_PARAMETER_LIMIT:g} "
                                  f"to {SURFACE_PARAMETER_LIMIT:g}")
            params[key] = number
        else:
            known = ", ".join(["n", "nu", "nv", "size", "u0", "u1", "v0", "v1", *SURFACES[name].defaults])
            raise DesignError(f"surface {name!r} has no option {key!r}; options: {known}")
    if domain:
        spec = SURFACES[name]
        u0, u1, v0, v1 = (domain.get(k, d) for k, d in zip(("u0", "u1", "v0", "v1"), spec.domain, strict=True))
        lo_u, hi_u, lo_v, hi_v = spec.valid
        if not (lo_u <= u0 < u1 <= hi_u and lo_v <= v0 < v1 <= hi_v):
            raise DesignError(f"surface {name!r}: parameter domain u {u0}..{u1}, v {v0}..{v1} must be increasing "
                              f"and within u {lo_u}..{hi_u}, v {lo_v}..{hi_v}")
        kwargs["domain"] = (u0, u1, v0, v1)
    return DesignSurface(params=params, **kwargs)
