"""pyramid (Fig. 20): B boxes whose top is shrunk to one apex vertex (s_f = 0).

The ``pyramid`` option does the same for the other kinds whose box tops are not shared (CB,
double); their settings are then this kind's over their own (:meth:`KindSpec.solver_defaults`).
"""
from __future__ import annotations

from .b import boxes_on_every_face
from .registry import KindSpec, SolverDefaults, register


def build(base, cb_parity, origin, hexagons):
    """Build B's boxes named pyramid (the registry collapses their tops, ``pyramid=True``)."""
    return boxes_on_every_face(base, "pyramid", origin)


SPEC = register(KindSpec(
    name="pyramid", position=6, build=build, aliases=("pyramids",),
    description="pyramid boxes: the top shrunk to a point (s_f = 0)",
    # the prefit of M-bar to M turns the apex-hinged triangles of pyramids into each other; taller
    # pyramids (CB's 0.5) overlap in M-bar (docs/decisions.md, pyramid boxes)
    defaults=SolverDefaults(sf=0.0, prefit_iterations=0, height=0.3),
    pyramid=True))
