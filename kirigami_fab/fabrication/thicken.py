"""Thick plates from the faces of a kirigami: mitred along folds, square along cuts (pure numpy).

Every face of M becomes a *plate*: the slab between the face's plane (the membrane surface, where
the hinge is) and that plane offset by the thickness ``t`` to the chosen side, bounded by one
side plane per edge.

* Cut edges end **square**: the side plane is perpendicular to the face through the edge.
* Fold edges use the ``joint``:
  - ``"mitre"`` -- the bisector plane of the dihedral between the two faces' planes (through
    their common line), shared exactly by both plates, so neighbours meet without overlap or
    gap at the folded angle. Unfolded, the mitres are V-grooves whose opening on the far side is
    ``2 t tan(rho/2)`` for a fold of angle ``rho`` closing toward the plates, which is the
    rigid-pivot hinge gap of a fold in sheet of thickness ``t``.
  - ``"square"`` -- the plates as a laser cuts them: perpendicular to the face, set back from the
    hinge line by half the hinge gap of that edge (``gaps``). Whether those gaps suffice is what
    :func:`~kirigami_fab.fabrication.plate_interference.interference` checks.
  A hinge gap ``g`` given with ``"mitre"`` sets each mitre back by ``g/2`` (measured on the
  membrane surface), i.e. a clearance.

Cut edges that close up in M (the box corners) end square too, or are mitred with
``seams="mitre"``. Where two plates that share only a corner in M still collide (the sides of two
boxes at a flat face's corner in CB, the two sides at an inside box corner), the square cut end
at that corner is bevelled about its edge until the plate stays on its side of the two faces'
bisector plane (:func:`~kirigami_fab.fabrication.plate_joints.relieve_corners`, on by default
with mitres). Plates too thick for their face (the far side would turn inside out) are skipped and
reported, like degenerate faces. :func:`~kirigami_fab.fabrication.plate_interference.interference`
measures what overlap is left: total volume and the worst pairs.

Each plate is described once in its face's own frame by a :class:`PlateRecipe` (per edge a tilt
and a setback) and placed twice: on M (folded) and on M-bar (flat, the sheet as cut), so both
models hold the same solids. The folded mitres are built from the shared bisector planes, which
keeps them interference-free even where the solver left the faces slightly non-planar.

A plate is a hexahedron with planar faces: vertices 0..3 on the membrane surface (in the face's
vertex order), 4..7 on the far side. An edge of zero length (the apex of a pyramid, s_f = 0)
makes a triangular prism (two vertices coincide); faces of zero area (the pyramid's top) get no
plate and are listed in ``skipped``.

Modules: :mod:`~kirigami_fab.fabrication.plates` (recipe, plates, the hexahedron tables shared with
the STEP writer), :mod:`~kirigami_fab.fabrication.plate_joints` (cuts, mitres, seams, setbacks,
corner relief), :mod:`~kirigami_fab.fabrication.plate_interference` (overlap); this module joins them.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .plate_joints import folded_plates, plate_recipe, relieve_corners
from .plates import PlateRecipe, Plates, place_plates


@dataclass(frozen=True, eq=False)
class ThickModel:
    """The folded and the flat plates of one kirigami, made from one recipe."""

    recipe: PlateRecipe
    folded: Plates
    flat: Plates

    @property
    def skipped(self) -> dict:
        return self.recipe.skipped


def thicken(result, thickness: float, *, side: str = "outside", joint: str = "mitre", seams: str = "square",
            gaps=None, cut_setbacks=None, labels=None, relief: bool | None = None,
            min_size: float = 1e-6) -> ThickModel:
    """Plates of ``thickness`` for every face of ``result`` (a KirigamiResult), folded and flat.

    gaps      None, a number, or (E,) per edge of ``result.topology.edges``: hinge gap (mm) of each
              fold (cuts ignore it); each plate is set back by half of it.
    cut_setbacks  None or (E,): how far (mm) the square end of each cut edge is set back
              (a corner relief cut into the sheet; see :func:`square_setbacks`).
    seams     "square" (cuts end square, also where two cut edges close up in M; where such
              plates collide the relief bevels them) or "mitre": the cut edges that meet in M
              (the box corners, closing pairs) are mitred like folds (leaves corner contacts of
              other plates at those vertices unresolved on curved designs).
    labels    None (``"F<face>"``) or one name per face of M.
    relief    bevel cut ends where plates sharing only a corner overlap (:func:`relieve_corners`);
              default: on for ``joint="mitre"`` (a bevel is not a laser cut, so off for "square")
    min_size  faces smaller than this (relative to the mean edge length, in length and area)
              count as degenerate and are skipped.
    """
    topology = result.topology
    recipe = plate_recipe(result.M, result.Mbar3, topology, thickness, side=side, joint=joint, seams=seams,
                          gaps=gaps, cut_setbacks=cut_setbacks, min_size=min_size)
    if relief is None:
        relief = joint == "mitre"
    recipe = _drop_unfit(result, recipe)
    if relief:
        recipe, _ = relieve_corners(result.M, topology, recipe)
        recipe = _drop_unfit(result, recipe)
    folded = folded_plates(result.M, topology, recipe, labels=labels)
    flat = place_plates(result.Mbar3, topology, recipe, labels=labels)
    return ThickModel(recipe=recipe, folded=folded, flat=flat)


def _drop_unfit(result, recipe: PlateRecipe) -> PlateRecipe:
    """The recipe without the faces whose plate does not fit in the folded or the flat state."""
    unfit = np.union1d(folded_plates(result.M, result.topology, recipe).unfit,
                       place_plates(result.Mbar3, result.topology, recipe).unfit)
    if not len(unfit):
        return recipe
    keep = np.array(recipe.keep)
    keep[unfit] = False
    skipped = dict(recipe.skipped)
    for f in unfit:
        skipped[int(f)] = f"a plate {recipe.thickness:g} mm thick does not fit (its far side turns inside out)"
    return replace(recipe, keep=keep, skipped=dict(sorted(skipped.items())))
