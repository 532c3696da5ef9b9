"""Whether a generated base mesh (with its cut polylines) serves a kirigami kind.

Checked the way ``solve`` will read it, from the kind's
:class:`~kirigami_fab.kinds.registry.BaseNeeds`: a checkerboard kind needs the uncut mesh
2-colourable with even interior valences, a kind that needs a principal net one. Used by
``kirigami-fab base --for KIND`` so that it never writes a mesh the kind refuses.
"""
from __future__ import annotations

import warnings

from ..errors import DesignError
from ..mesh.quad_cuts import cut_base_mesh
from ..mesh.quadmesh import QuadMesh
from ..topology.boxes import checkerboard_boxes
from .needs import principal_net_measure
from .registry import get_kind


def kind_problem(mesh: QuadMesh, cuts, kind: str) -> str | None:
    """None when ``mesh`` with ``cuts`` serves ``kind`` (any registered kind), else what is wrong (one line)."""
    needs = get_kind(kind).needs
    if needs.two_colourable or needs.even_valence:
        try:
            if cuts:
                cut, origin = cut_base_mesh(mesh, cuts)
                checkerboard_boxes(cut, 0, origin)
            else:
                checkerboard_boxes(mesh, 0)
        except DesignError as exc:
            return str(exc).split(": ", 1)[-1]
    if needs.principal:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            measure = principal_net_measure(mesh)
        if not measure["principal"]:
            return (f"not a principal net (orthogonality off by up to {measure['angle_dev_regular_max_deg']:.1f} deg, "
                    f"planarity up to {measure['planarity_max']:.1e})")
    return None
