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


def needs_checkerboard(kind: str | None) -> bool:
    """Whether the kind's boxes sit on one colour of a checkerboard (the seams must keep the colours)."""
    return kind is not None and bool(get_kind(kind).needs.two_colourable)


def needs_principal_net(kind: str) -> bool:
    """Whether the kind needs (or is advised) a principal curvature net as its base mesh."""
    needs = get_kind(kind).needs
    return bool(needs.principal or needs.principal_advised)


def base_mesh_for_kind(surface, options, kind: str):
    """The base mesh of ``surface`` that serves ``kind``: the generator's first layout that does.

    :func:`~kirigami_fab.basemesh.remesh.generate_base_mesh` with ``options``, then its other seam /
    singularity layouts. When none does, a DesignError saying why. ``kirigami-fab base --for KIND`` and the FreeCAD
    workbench's principal remeshing.
    """
    from dataclasses import replace

    from ..basemesh.remesh import generate_base_mesh

    if needs_checkerboard(kind) and not options.checkerboard:
        options = replace(options, checkerboard=True)
    result = generate_base_mesh(surface, options)
    problem = kind_problem(result.mesh, result.cuts, kind)
    tried = [f"{options.seams or 'default'} seams, {options.singularities}: {problem}"]
    # the layout decides the colouring across seams and slits. A kind that needs a principal net
    # gets no irregular vertices (their faces are off a principal net by construction, and would only
    # be hidden from its check); one chart with open slits keeps every vertex regular
    needs = get_kind(kind).needs
    layouts = [] if not needs.two_colourable else [("open", "slits")] if needs.principal else \
        [("close", "vertices"), ("open", "slits")]
    for seams, singularities in layouts:
        if problem is None:
            break
        if (seams, singularities) == (options.seams, options.singularities):
            continue
        try:
            candidate = generate_base_mesh(surface, replace(options, seams=seams, singularities=singularities))
        except (DesignError, ValueError) as exc:
            tried.append(f"{seams} seams, {singularities}: {exc}")
            continue
        problem = kind_problem(candidate.mesh, candidate.cuts, kind)
        tried.append(f"{seams} seams, {singularities}: {problem}")
        if problem is None:
            result = replace(candidate, notes=tuple(candidate.notes) + (
                f"for {kind}: seams {seams}, singularities {singularities} (the defaults do not serve it)",))
    if problem is None and tried[1:] == [] and needs.two_colourable and not surface.is_disk \
            and (options.seams, options.singularities) != ("open", "slits"):
        # closed surfaces and handles: the colour-keeping seams can cost the net its quality (the
        # translations rounded to every other lattice point); one chart with open slits has no seams
        result = _better_net(result, surface, replace(options, seams="open", singularities="slits"), kind)
    if problem is not None:
        raise DesignError(f"no base mesh for {kind} kirigami from this surface ({'; '.join(tried)}); its principal "
                          f"field has singularities a {kind} kirigami cannot follow: use B or C kirigami, or cut "
                          "the surface into patches free of them")
    return result


def _better_net(result, surface, options, kind: str):
    """The base mesh made with ``options`` (one chart, open slits) when it serves ``kind``, else ``result``.

    Not chosen by a net measure: on the corpus's closed surfaces and handles CB converged on every
    one-chart mesh and failed on the seamed mesh of 4 of 9, whichever had the smaller largest,
    mean or 95th-percentile planarity error (docs/decisions.md, layout choice of base --for).
    """
    from dataclasses import replace

    from ..basemesh.remesh import generate_base_mesh

    try:
        candidate = generate_base_mesh(surface, options)
    except (DesignError, ValueError):
        return result
    if kind_problem(candidate.mesh, candidate.cuts, kind) is not None:
        return result
    return replace(candidate, notes=tuple(candidate.notes) + (
        f"for {kind}: seams {options.seams}, singularities {options.singularities} (no seams to keep the "
        f"colours across; planarity {candidate.quality.planarity_max:.2e} against the seamed mesh's "
        f"{result.quality.planarity_max:.2e})",))


def base_mesh_from_triangles(vertices, triangles, kind: str, faces: int = 200, *, name: str = "surface",
                             source: str = "<memory>"):
    """(base mesh result, notes) from a triangle surface for ``kind``.

    The repairs ``kirigami-fab base`` makes (:func:`~kirigami_fab.mesh.repair.repair_triangles`),
    then the principal-field generator (:func:`base_mesh_for_kind`): what ``kirigami-fab base INPUT
    --field principal --faces N --for KIND`` does to a mesh file, for callers that hold the
    triangles (the FreeCAD workbench).
    """
    from ..basemesh.remesh import BaseMeshOptions
    from ..mesh.repair import repair_triangles

    surface, repairs = repair_triangles(vertices, triangles, name=name, source=source)
    options = BaseMeshOptions(field="principal", faces=int(faces), checkerboard=needs_checkerboard(kind))
    result = base_mesh_for_kind(surface, options, kind)
    return result, tuple(repairs) + tuple(result.notes)
