"""Tolerances of the a-posteriori verification (issue: solver core, 'Must show')."""
from dataclasses import dataclass


@dataclass(frozen=True)
class Tolerances:
    l_err: float = 1e-5          # relative L2 error of edge lengths (Fig. 17)
    planarity_max: float = 1e-3  # diagonal distance / mean edge length
    closure: float = 1e-6        # closing-pair distance / mean edge length
    surface_err_max: float = 5e-3  # base vertex distance to reference / bbox diagonal
    min_box_height: float = 1e-3  # box height / mean edge length: boxes must stand up
    zero_area: float = 1e-12     # relative face area below which a face is degenerate


DEFAULT_TOLERANCES = Tolerances()
