"""Preview pictures: M and M-bar side by side, faces coloured by an error (matplotlib, Agg)."""
from __future__ import annotations

import textwrap

import numpy as np

from .geometry.curvature import face_field_on_M, unfolding_curvature
from .io.atomic import atomic_path
from .result import KirigamiResult


def _figure():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def save_preview(result: KirigamiResult, path, *, field: np.ndarray | None = None, label: str | None = None,
                 dpi: int = 110) -> None:
    """Write ``path`` (PNG): folded M (3D) and the unfolding M-bar.

    Coloured by ``field`` (default: per-face planarity error, log scale).
    """
    plt = _figure()
    from matplotlib import colors
    from matplotlib.collections import PolyCollection
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    faces = result.faces
    values = result.face_planarity if field is None else np.asarray(field)
    if field is None:
        label = label or "planarity error (diagonal distance / mean edge)"
        floor = max(float(values.max()) * 1e-4, 1e-12)
        norm = colors.LogNorm(vmin=floor, vmax=max(float(values.max()), floor * 10))
        values = np.maximum(values, floor)
    else:
        lim = float(np.abs(values).max()) or 1.0
        norm = colors.TwoSlopeNorm(vmin=-lim, vcenter=0.0, vmax=lim) if values.min() < 0 < values.max() \
            else colors.Normalize(vmin=float(values.min()), vmax=float(values.max()) or 1.0)
    cmap = plt.get_cmap("viridis" if field is None else "coolwarm")
    face_colours = cmap(norm(values))

    fig = plt.figure(figsize=(13, 6.2))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    M = result.M
    ax3.add_collection3d(Poly3DCollection(M[faces], facecolors=face_colours, edgecolors=(0, 0, 0, 0.35),
                                          linewidths=0.2))
    lo, hi = M.min(axis=0), M.max(axis=0)
    centre, half = (lo + hi) / 2, (hi - lo).max() / 2
    for setter, c in zip((ax3.set_xlim, ax3.set_ylim, ax3.set_zlim), centre, strict=True):
        setter(c - half, c + half)
    ax3.set_box_aspect((1, 1, 1))
    ax3.view_init(elev=35, azim=-60)
    ax3.set_title(f"M: folded {result.kind} kirigami ({result.topology.n_faces} faces)")
    ax2 = fig.add_subplot(1, 2, 2)
    ax2.add_collection(PolyCollection(result.Mbar[faces], facecolors=face_colours, edgecolors=(0, 0, 0, 0.5),
                                      linewidths=0.2))
    at_fault = _faces_at_fault(result)
    if at_fault.any():
        red = (0.85, 0.05, 0.05, 1.0)
        ax3.add_collection3d(Poly3DCollection(M[faces[at_fault]], facecolors=(0, 0, 0, 0), edgecolors=red,
                                              linewidths=1.2))
        ax2.add_collection(PolyCollection(result.Mbar[faces[at_fault]], facecolors=(0, 0, 0, 0), edgecolors=red,
                                          linewidths=1.2))
    ax2.autoscale_view()
    ax2.set_aspect("equal")
    ax2.set_title("M-bar: unfolding (mm)")
    sm = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
    fig.colorbar(sm, ax=[ax3, ax2], shrink=0.7, label=label)
    verdict = "converged" if result.converged else "NOT converged: " + "; ".join(result.failed)
    m = result.metrics
    title = f"{verdict}   L-Err {m.l_err:.1e}  Pl-Err {m.planarity_max:.1e}  Pr-Err {m.surface_err_max:.1e}"
    diagnosis = result.parameters.get("diagnosis")
    if diagnosis:
        title += "\n" + "\n".join(textwrap.wrap(f"{diagnosis['summary']} (faces at fault outlined in red)", 160))
    fig.suptitle(title, fontsize=9)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
    plt.close(fig)


def _faces_at_fault(result: KirigamiResult) -> np.ndarray:
    """(F,) bool: faces of M whose base face the diagnosis names."""
    diagnosis = result.parameters.get("diagnosis") or {}
    named = np.asarray(diagnosis.get("base_faces", []), dtype=np.int64)
    return np.isin(result.topology.face_base, named) if len(named) else np.zeros(len(result.faces), dtype=bool)


def save_curvature_preview(result, path, K: np.ndarray | None = None) -> np.ndarray:
    """Write a preview coloured by K read off the unfolding (Fig. 9); returns the per-face K of M."""
    K = unfolding_curvature(result) if K is None else np.asarray(K)
    field = face_field_on_M(result, np.nan_to_num(K, nan=0.0))
    save_preview(result, path, field=field, label="Gauss curvature K (1/mm^2) read off M-bar (0 on the border ring)")
    return field
