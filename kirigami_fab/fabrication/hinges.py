r"""Hinge-width compensation for thick sheets with a membrane hinge (plywood + felt).

The plywood (thickness ``t``) is cut through along every fold; a membrane (felt, thickness
``t_m``) laminated on one side holds the panels together and bends. Model, in the cross-section
perpendicular to a fold (exact for the prismatic neighbourhood of a straight fold line):

* the membrane's mid-plane is the neutral line; its length is preserved;
* the plywood corner farthest from it is at ``t_eff = t + t_m / 2``;
* the fold angle is ``rho = pi - theta`` (theta: dihedral angle on the plywood side), the
  magnitude of :attr:`KirigamiResult.fold_angles`.

**Folding toward the plywood** (the membrane is on the outside). The free membrane in the gap
of width ``g`` bends into a circular arc of length ``g`` and turning angle ``rho``, radius
``R = g / rho``; each panel stays perpendicular to the arc at its end, so the panels' inner faces
lie on radii of the arc and meet at its centre after a distance ``R``. The panels' far corners
(at ``t_eff`` from the neutral line) just touch when ``R = t_eff``::

    g_arc = t_eff * rho                                  (default, hinge_model = "arc")

If the membrane instead acts as a single pivot on the fold line (a stiff felt that creases),
each panel turns by rho/2 about that point and the corner ``(g/2, t_eff)`` reaches the symmetry
plane when::

    g_pivot = 2 * t_eff * tan(rho / 2)                   (hinge_model = "pivot")

(the top opening of a V-groove whose faces meet at rho; always >= g_arc, so it is the
conservative choice). Example: t = 1.5, t_m = 1, rho = 90 deg: g_arc = 3.14, g_pivot = 4.0 mm.

**Folding toward the membrane** (the membrane is inside the fold): the panels turn apart on the
plywood side, so no gap is needed: ``g = 0`` and a single cut line (of kerf width) separates the
panels.

A gap ``g <= kerf`` is cut as a single line; a wider gap becomes a slot of width ``g`` removed
from the material (the kerf-compensated cut path around it is ``g - kerf`` wide). The side the
membrane goes on is chosen (``membrane_side = "auto"``) to minimise the removed slot area.
:func:`folded_panels` builds the thick-plate model used by the tests.
"""
from __future__ import annotations

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import Polygon


def hinge_gap(rho, t: float, t_membrane: float, toward_membrane, model: str = "arc") -> np.ndarray:
    """(m,) material gap (mm) that lets panels close to fold angle ``rho`` without collision."""
    rho = np.abs(np.asarray(rho, dtype=np.float64))
    t_eff = t + 0.5 * t_membrane
    if model == "arc":
        gap = t_eff * rho
    elif model == "pivot":
        gap = 2.0 * t_eff * np.tan(np.minimum(rho, np.pi - 1e-9) / 2.0)
    else:
        raise ValueError(f"unknown hinge model {model!r}")
    return np.where(np.asarray(toward_membrane, dtype=bool), 0.0, gap)


def choose_membrane_side(folds, t: float, t_membrane: float, model: str, side: str) -> str:
    """'top' or 'bottom' (of M-bar): ``side`` unless 'auto', then the one removing less material."""
    if side != "auto":
        return side
    areas = {}
    for s in ("bottom", "top"):
        toward = folds.closes_toward == s
        areas[s] = float(np.sum(hinge_gap(folds.rho, t, t_membrane, toward, model) * folds.lengths))
    return "bottom" if areas["bottom"] <= areas["top"] else "top"


def slot_polygons(segments: np.ndarray, gaps: np.ndarray) -> np.ndarray:
    """(m,) strips of width gaps[i] centred on segments[i], with flat ends at the vertices."""
    lines = shapely.linestrings(segments)
    return shapely.buffer(lines, gaps / 2.0, cap_style="flat", join_style="mitre")


def folded_panels(gap: float, t: float, t_membrane: float, rho: float, toward_membrane: bool,
                  model: str = "arc", length: float | None = None) -> tuple[Polygon, Polygon]:
    """Cross-sections of the two plywood panels folded by ``rho`` (thick-plate model).

    Flat state: membrane in -t_m <= z <= 0, plywood in 0 <= z <= t, panels at |x| >= gap/2.
    The fold closes toward +z (the plywood) unless ``toward_membrane``. Returns (left, right).
    """
    L = 10.0 * (t + t_membrane) if length is None else length
    right = Polygon([(gap / 2, 0), (gap / 2 + L, 0), (gap / 2 + L, t), (gap / 2, t)])
    zc = -t_membrane / 2.0          # neutral line of the membrane
    sign = -1.0 if toward_membrane else 1.0
    phi = sign * rho / 2.0          # right panel turns counter-clockwise when closing toward +z
    if model == "arc" and gap > 0:
        R = gap / rho
        centre = np.array([0.0, zc + sign * R])
        end = centre + R * np.array([np.sin(rho / 2), -sign * np.cos(rho / 2)])
        moved = affinity.rotate(right, phi, origin=(gap / 2, zc), use_radians=True)
        moved = affinity.translate(moved, end[0] - gap / 2, end[1] - zc)
    else:  # pivot about the membrane's neutral line on the fold
        moved = affinity.rotate(right, phi, origin=(0.0, zc), use_radians=True)
    left = affinity.scale(moved, xfact=-1.0, origin=(0.0, 0.0))
    return left, moved
