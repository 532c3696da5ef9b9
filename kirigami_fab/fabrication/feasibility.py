"""Can a solved kirigami be cut from a material: its size against the bed, kerf and hinge slots against its faces."""
from __future__ import annotations

import math

import numpy as np

from ..errors import ExportError
from .folds import fold_lines
from .hinges import hinge_gap
from .materials import Material


#: an unfolding smaller than this (mm across) is far below any sheet: a unit mistake
SMALLEST_DESIGN_MM = 10.0
#: an unfolding larger than this many bed diagonals is far above any sheet
LARGEST_DESIGN_BEDS = 100.0


def face_widths(result) -> np.ndarray:
    """(F,) width of every M-bar face: its area over its longest edge (mm)."""
    p = np.asarray(result.Mbar)[result.faces]
    x, y = p[..., 0], p[..., 1]
    area = 0.5 * np.abs((x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y).sum(axis=1))
    longest = np.linalg.norm(p - np.roll(p, -1, axis=1), axis=2).max(axis=1)
    return np.divide(area, longest, out=np.zeros_like(area), where=longest > 0)


def check_features(result, material: Material) -> None:
    """Raise ExportError when the design is far from sheet size or kerf or slots erase faces.

    A design far from sheet size is a --units mistake; for erased faces the message names the
    narrowest face (the kerf or the hinge slots would erase it).
    """
    mbar = np.asarray(result.Mbar)
    extent = float((mbar.max(axis=0) - mbar.min(axis=0)).max()) if len(mbar) else 0.0
    bed = math.hypot(material.layout.bed_width, material.layout.bed_height)
    if extent < SMALLEST_DESIGN_MM:
        raise ExportError(f"the unfolding is {extent:.3g} mm across, far below a sheet of {material.name}; "
                          "if the design is not in mm, give --units (cm, m, in)")
    if extent > LARGEST_DESIGN_BEDS * bed:
        raise ExportError(f"the unfolding is {extent:.3g} mm across, {extent / bed:.0f} times the bed diagonal; "
                          "if the design is not in mm, give --units (cm, m, in)")
    widths = face_widths(result)
    real = widths > 1e-9 * extent                  # pyramid tops and other point faces have no width
    pyramid = result.kind == "pyramid" or bool(result.parameters.get("pyramid", False))
    if not real.all() and not pyramid:
        face = int(np.flatnonzero(~real)[0])
        sf = result.parameters.get("sf")
        because = f" (sf = {sf:g} collapses the box tops)" if isinstance(sf, (int, float)) and sf <= 1e-9 else ""
        raise ExportError(f"face {face} of the unfolding has no area{because}; the outline cannot be cut: "
                          "solve with --sf > 0 (or pyramid boxes)")
    if not real.any():
        return
    narrowest = int(np.flatnonzero(real)[np.argmin(widths[real])])
    width = float(widths[narrowest])
    kerf = material.geometric_kerf
    if kerf >= width:
        raise ExportError(f"kerf {kerf:g} mm of {material.name} would erase features: face {narrowest} of the "
                          f"unfolding is {width:.3g} mm wide; scale the design up (--units) or use kerf_compensation "
                          "= software / a finer kerf")
    if material.fold.method == "membrane":
        folds = fold_lines(result)
        if len(folds.rho):
            gaps = hinge_gap(folds.rho, material.thickness, material.fold.membrane_thickness,
                             np.zeros(len(folds.rho), dtype=bool), material.fold.hinge_model)
            side = np.where(real[folds.faces], widths[folds.faces], np.inf).min(axis=1)
            erased = 0.5 * gaps >= side
            if erased.any():
                k = int(np.argmax(np.where(erased, 0.5 * gaps - side, -np.inf)))
                face = int(folds.faces[k][np.argmin(widths[folds.faces[k]])])
                raise ExportError(f"hinge slots of {material.name} (up to {gaps[k]:.3g} mm at a "
                                  f"{np.degrees(abs(folds.rho[k])):.0f} deg fold) would erase face {face} of the "
                                  f"unfolding ({widths[face]:.3g} mm wide); scale the design up or use a thinner "
                                  "material")
