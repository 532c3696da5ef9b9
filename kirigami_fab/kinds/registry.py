"""The registry of kirigami kinds.

One :class:`KindSpec` per kind, looked up by name or alias in any case (:func:`get_kind`). Every
module of this package registers its kind when imported (:mod:`kirigami_fab.kinds` imports them
all), the way boxes.py finds its generators.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace

import numpy as np

from ..errors import DesignError
from ..mesh.quadmesh import QuadMesh
from ..solver.correspondence import FLOOR_SHARE
from ..topology.closing import collapse_tops
from ..topology.model import KirigamiTopology


@dataclass(frozen=True)
class SolverDefaults:
    """Solver settings of a kind.

    Used where the caller leaves them None (None here: the value of :data:`COMMON_DEFAULTS`, the
    settings of B).
    """

    sf: float | None = None                  # box-top size factor
    w_fair: float | None = None              # fairness weight
    w_planarity: float | None = None         # planarity weight
    iterations: int | None = None            # LM iterations of the first round
    prefit_iterations: int | None = None     # LM iterations fitting M-bar to the initial M
    height: float | None = None              # box height / mean edge length
    lag_regularisers: bool | None = None     # decaying penalties lag one iteration (solver.lm)

    def over(self, under: SolverDefaults) -> SolverDefaults:
        """These settings where given, else those of ``under``."""
        return replace(under, **dict(self.items()))

    def items(self) -> tuple[tuple[str, object], ...]:
        """(name, value) of the settings given here."""
        return tuple((f.name, getattr(self, f.name)) for f in fields(self) if getattr(self, f.name) is not None)


#: the settings of B, which every kind starts from
COMMON_DEFAULTS = SolverDefaults(sf=0.5, w_fair=1e-4, w_planarity=1e-2, iterations=50, prefit_iterations=10,
                                 height=0.3, lag_regularisers=True)


@dataclass(frozen=True)
class BaseNeeds:
    """What a kind needs of its base mesh (checked before the solve)."""

    principal: bool = False        # a principal curvature net (a warning when far from one)
    principal_advised: bool = False  # no need, but a warning (naming the remeshing) when far from a principal net
    two_colourable: bool = False   # faces coloured as a checkerboard (boxes on one colour)
    even_valence: bool = False     # even valence at every inner vertex


@dataclass(frozen=True, eq=False)
class BlockInputs:
    """What a kind's energy blocks are built from (the solve pipeline's problem so far)."""

    topology: KirigamiTopology
    unknowns: object                 # solver.unknowns.Unknowns
    classes: np.ndarray              # (V,) closing class (unknown of M) of every vertex
    base: QuadMesh
    scale: float                     # mean edge length of the base mesh
    w_fair: float
    w_prox: float


#: builds the topology: (base, cb_parity, cut origin or None, hexagons) -> topology of the kind
TopologyBuilder = Callable[[QuadMesh, int, "np.ndarray | None", bool], KirigamiTopology]


@dataclass(frozen=True)
class KindSpec:
    """Everything that makes one kind of box kirigami (paper 3.1, 5.1, 5.2).

    The hooks are called by the solve pipeline (:mod:`kirigami_fab.pipeline`) at its stages:
    ``extra_blocks(inputs) -> (nonlinear, linear)`` energy blocks appended to the common ones
    (:class:`BlockInputs`); ``adjust_initial(topology, base_faces, B, M0) -> M0``
    the initial guess's fix-up; ``post_check(M, topology, base_faces, metrics, failed, tolerances)
    -> (metrics, failed)`` checks after the verification. ``shape_blocks`` names linear blocks
    that the polish stage re-centres and, as a last resort, drops.
    """

    name: str                                   # as the topology, reports and menus spell it
    description: str                            # one line, for the CLI help and the workbench
    position: int                               # place in lists and menus
    build: TopologyBuilder
    aliases: tuple[str, ...] = ()
    defaults: SolverDefaults = field(default_factory=SolverDefaults)
    needs: BaseNeeds = field(default_factory=BaseNeeds)
    pyramid: bool = False                       # boxes are pyramids (top shrunk to a point)
    allows_pyramid: bool = True                 # the pyramid option applies (box tops not shared)
    allows_hexagons: bool = False               # the planar-hexagon option applies
    checkerboard: bool = False                  # boxes on one colour of a checkerboard (cb_parity chooses)
    user_top_size: bool = False                 # menus offer the box-top size s_f (else the kind fixes it)
    seamless_tops: bool = False                 # the box tops form one mesh (K can be read off M-bar)
    hole_corners: int | None = None             # corners per base-vertex valence of a hole (None: not one sheet)
    umbilic_cuts: bool = False                  # cut M-bar open at inner vertices of valence >= 6
    umbilic_height: float | None = None         # default height there (with those cuts, if any)
    expansion_floor: float = FLOOR_SHARE        # share of the wished expansion every box keeps (correspondence)
    boundary_proximity: bool = True             # boundary base vertices held across the design's boundary too
    auto_cut_expansion: float | None = None     # cut the base mesh when its unfolding expands more (solver.auto_cut)
    repair_collisions: bool = False             # the local repair pulls colliding boxes of M apart too (solver.repair)
    retry_height: float | None = None           # a failed solve without collisions, with boxes below the wished
    # height, is solved again with boxes this many times higher (when the height was not given; pipeline.solve)
    retry_uncut: bool = False                   # a solve the automatic cuts leave unconverged is redone without them
    planarity_escalation: float | None = None   # planarity weight of the later proximity rounds, where the first
                                                # leaves planarity outside its tolerance (pipeline.optimise)
    bbar_orientation: bool = False              # a B-bar with flipped cells whose prefitted M-bar folds over is built
                                                # again with the floor the automatic cuts use (pipeline.build_problem)
    shape_blocks: tuple[str, ...] = ()
    extra_blocks: Callable | None = None
    adjust_initial: Callable | None = None
    post_check: Callable | None = None
    proximity_escalation: float | None = None   # base vertices the solve leaves off the reference are pulled back
    # in extra rounds, their proximity weight this many times higher each round they are still off (pipeline.settle)

    def solver_defaults(self, pyramid: bool = False) -> SolverDefaults:
        """The kind's settings over the common ones; with ``pyramid`` those of pyramid boxes over them."""
        resolved = self.defaults.over(COMMON_DEFAULTS)
        if pyramid and not self.pyramid:
            resolved = get_kind("pyramid").defaults.over(resolved)
        return resolved


_KINDS: dict[str, KindSpec] = {}
_LOOKUP: dict[str, str] = {}


def register(spec: KindSpec) -> KindSpec:
    """Add a kind to the registry (at import of its module)."""
    keys = [spec.name.lower(), *(alias.lower() for alias in spec.aliases)]
    for key in keys:
        if key in _LOOKUP and _LOOKUP[key] != spec.name:
            raise ValueError(f"kind name {key!r} of {spec.name} is taken by {_LOOKUP[key]}")
    _KINDS[spec.name] = spec
    _LOOKUP.update((key, spec.name) for key in keys)
    return spec


def all_kinds() -> tuple[KindSpec, ...]:
    """Every registered kind, in menu order."""
    return tuple(sorted(_KINDS.values(), key=lambda spec: spec.position))


def kind_names() -> tuple[str, ...]:
    return tuple(spec.name for spec in all_kinds())


def get_kind(kind: str | KindSpec) -> KindSpec:
    """The kind named ``kind`` (a name or alias, any case)."""
    if isinstance(kind, KindSpec):
        return kind
    name = _LOOKUP.get(str(kind).lower())
    if name is None:
        raise DesignError(f"unknown kirigami type {kind!r}; expected one of {', '.join(kind_names())}")
    return _KINDS[name]


def defaults_help(setting: str) -> str:
    """'0.3; CB 0.5' -- the common default of a setting and the kinds that differ, for help texts."""
    common = getattr(COMMON_DEFAULTS, setting)
    differ = [f"{spec.name} {getattr(spec.defaults, setting):g}" for spec in all_kinds()
              if getattr(spec.defaults, setting) is not None and getattr(spec.defaults, setting) != common]
    return "; ".join([f"{common:g}", *differ])


def build_topology(base: QuadMesh, kind: str = "B", *, cb_parity: int = 0, pyramid: bool = False,
                   hexagons: bool = False, cut_origin=None) -> KirigamiTopology:
    """Topology of a box kirigami of ``kind`` over ``base``.

    ``pyramid``: pyramid boxes (kinds whose box tops are not shared); ``hexagons``: planar hexagons
    of double-sided boxes; ``cut_origin`` (n_base,): the original vertex of every base vertex of a
    base mesh cut open (:func:`kirigami_fab.mesh.quad_cuts.cut_base_mesh`), closed again in M.
    """
    spec = get_kind(kind)
    pyramid = bool(pyramid) or spec.pyramid
    if pyramid and not spec.allows_pyramid:
        raise DesignError(f"pyramid boxes are not possible in {spec.name} kirigami (their box tops share corners)")
    if hexagons and not spec.allows_hexagons:
        raise DesignError("the planar-hexagon condition belongs to double-sided boxes (--type double)")
    origin = None
    if cut_origin is not None:
        origin = np.asarray(cut_origin, dtype=np.int64)
        if origin.shape != (base.n_vertices,):
            raise DesignError(f"cut_origin must give one original vertex per base vertex ({base.n_vertices}), "
                              f"got shape {origin.shape}")
    topology = spec.build(base, cb_parity, origin, bool(hexagons))
    return collapse_tops(topology) if pyramid else topology
