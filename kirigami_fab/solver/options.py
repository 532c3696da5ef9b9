"""The options of a solve: :class:`SolveOptions` with the Levenberg-Marquardt ones inside (:class:`LMOptions`).

None means "the kind's setting" (:mod:`kirigami_fab.kinds`); values are checked here, when
the options are made.
"""
from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field, fields

import numpy as np

from ..errors import DesignError
from ..tolerances import DEFAULT_TOLERANCES, Tolerances

BACKENDS = ("auto", "cholmod", "superlu")
PROXIMITIES = ("plane", "surface")


@dataclass(frozen=True)
class LMOptions:
    """The sparse Levenberg-Marquardt optimisation (solver.lm)."""

    iterations: int | None = None            # of the first round (later rounds: half); None: the kind's
    backend: str = "auto"                    # sparse Cholesky: "auto" (CHOLMOD if installed), "cholmod", "superlu"
    penalty_decay: float = 0.3               # regularisers (fairness) scaled by this per accepted step ...
    penalty_floor: float = 1e-6              # ... down to this
    lag_regularisers: bool | None = None     # decaying penalties lag one iteration; None: the kind's

    def __post_init__(self):
        if self.iterations is not None and not (isinstance(self.iterations, (int, np.integer))
                                                and not isinstance(self.iterations, bool) and self.iterations >= 0):
            raise DesignError(f"iterations must be a non-negative whole number, got {self.iterations}")
        if self.backend not in BACKENDS:
            raise DesignError(f"backend must be one of {', '.join(BACKENDS)}, got {self.backend!r}")


@dataclass(frozen=True, eq=False)
class SolveOptions:
    """How to solve a design (see :func:`kirigami_fab.solve`).

    ``sf`` top-size factor: a number, one per base face or a callable of the face centroids
    (m, 3) -> (m,); ``height`` the wished box height / mean edge length (``minimal_height``: as
    low as the surface allows); weights are dimensionless (residuals are scaled by the mean edge
    length); ``cuts`` base-vertex polylines to cut open (invisible in M, visible in M-bar);
    ``reference`` (vertices (n, 3), triangles (t, 3)): the surface the base vertices stay near and
    Pr-Err is measured against (default: the analytic surface, or the base mesh), with
    ``proximity="surface"`` their closest points on it at every evaluation ("plane": tangent
    planes, re-projected between ``reprojection_rounds``); ``umbilic_cuts`` cuts the unfolding
    open where the kind cannot be one sheet (C at inner vertices of valence >= 6); ``auto_cuts``
    cuts it along mesh lines where its unfolding expands more than the kind's boxes absorb
    (:mod:`kirigami_fab.solver.auto_cut`); ``repair_defects`` re-seeds and re-optimises a few
    flipped or overlapping faces of M-bar left after the optimisation (:mod:`kirigami_fab.solver.repair`).
    """

    sf: float | np.ndarray | Callable | None = None
    height: float | None = None
    minimal_height: bool = False
    w_fair: float | None = None
    w_prox: float = 1e-2
    w_planarity: float | None = None
    orientation_weight: float = 1.0
    cb_parity: int = 0
    pyramid: bool = False
    hexagons: bool = False
    cuts: tuple | None = None
    reference: tuple | None = None
    proximity: str = "plane"
    collisions: bool = True
    umbilic_cuts: bool = True
    auto_cuts: bool = True
    repair_defects: bool = True
    merge_closing: bool = True
    prefit_iterations: int | None = None     # LM steps fitting M-bar to the initial M; None: the kind's
    reprojection_rounds: int = 3
    tolerances: Tolerances = DEFAULT_TOLERANCES
    lm: LMOptions = field(default_factory=LMOptions)

    @classmethod
    def from_settings(cls, **settings) -> SolveOptions:
        """Options from flat keywords (those of :class:`LMOptions` go into ``lm``).

        e.g. ``SolveOptions.from_settings(w_fair=1e-3, iterations=20)``.
        """
        lm_names = {f.name for f in fields(LMOptions)}
        unknown = sorted(set(settings) - lm_names - {f.name for f in fields(cls)} | ({"lm"} & set(settings)))
        if unknown:
            raise TypeError(f"unknown solve setting {unknown[0]!r}")
        lm = LMOptions(**{k: v for k, v in settings.items() if k in lm_names})
        return cls(lm=lm, **{k: v for k, v in settings.items() if k not in lm_names})

    def __post_init__(self):
        for name in ("w_fair", "w_prox", "w_planarity"):
            value = getattr(self, name)
            if value is not None and not (np.isfinite(value) and value >= 0.0):
                raise DesignError(f"{name} must be a non-negative number, got {value}")
        if self.height is not None and not (np.isfinite(self.height) and self.height > 0.0):
            raise DesignError(f"height must be a positive fraction of the edge length, got {self.height}")
        if self.proximity not in PROXIMITIES:
            raise DesignError(f"proximity must be 'plane' or 'surface', got {self.proximity!r}")
        if isinstance(self.sf, (str, os.PathLike)):
            raise DesignError(f"sf {self.sf!r}: give a number, one value per base face or a function "
                              "(read an s_f file with kirigami_fab.io.sf_map.read_sf_file)")
        if not isinstance(self.lm, LMOptions):
            raise DesignError(f"lm must be LMOptions, got {type(self.lm).__name__}")
        if self.reference is not None:
            vertices, triangles = (np.asarray(a) for a in self.reference)
            if vertices.ndim != 2 or vertices.shape[1] != 3 or triangles.ndim != 2 or triangles.shape[1] != 3 \
                    or len(triangles) == 0 or triangles.min() < 0 or triangles.max() >= len(vertices):
                raise DesignError("reference must be (vertices (n, 3), triangles (t, 3)) with valid indices")
            object.__setattr__(self, "reference", (vertices.astype(np.float64), triangles.astype(np.int64)))
        if self.cuts is not None:
            object.__setattr__(self, "cuts", tuple(self.cuts))
