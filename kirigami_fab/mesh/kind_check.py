"""Whether a generated base mesh (with its cut polylines) serves a kirigami kind, checked the way
``solve`` will read it: CB needs the uncut mesh 2-colourable with even interior valences, C a
principal net. Used by ``kirigami-fab base --for KIND`` so that it never writes a mesh the kind
refuses."""
from __future__ import annotations

import warnings

from ..errors import DesignError
from .quadmesh import QuadMesh


def kind_problem(mesh: QuadMesh, cuts, kind: str) -> str | None:
    """None when ``mesh`` with ``cuts`` serves ``kind`` ("B", "CB", "C"), else what is wrong (one line)."""
    kind = kind.upper()
    if kind == "CB":
        from ..topology.boxes import checkerboard_boxes
        from ..topology.kinds import cut_base_mesh

        try:
            if cuts:
                cut, origin = cut_base_mesh(mesh, cuts)
                checkerboard_boxes(cut, 0, origin)
            else:
                checkerboard_boxes(mesh, 0)
        except DesignError as exc:
            return str(exc).split(": ", 1)[-1]
    if kind == "C":
        from ..solver.kinds import principal_net_measure

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            measure = principal_net_measure(mesh)
        if not measure["principal"]:
            return (f"not a principal net (orthogonality off by up to {measure['angle_dev_regular_max_deg']:.1f} deg, "
                    f"planarity up to {measure['planarity_max']:.1e})")
    return None
