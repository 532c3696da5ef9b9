"""STEP export of the thick model: one named solid per face, folded (on M) and flat (on M-bar).

The plates come from :mod:`kirigami_fab.fabrication.thicken`, their hexahedron tables from
:mod:`kirigami_fab.fabrication.plates`. Each is an exact B-rep (planar faces on the plates' own
planes, shared edges, one closed shell) written as a ``MANIFOLD_SOLID_BREP`` named by its face label, all in one product per file (AP214, mm).

Two writers: the native one (:func:`write_plates_step`) emits those entities directly and is
fast; the OpenCascade one (:func:`plate_solids` + :func:`write_step_file`, through OCP, the
kernel cadquery ships: ``pip install kirigami_fab[step]``) builds TopoDS solids, which is also
what the fused solid and the read-back checks (:func:`read_step`, :func:`solid_report`) use.
This is the only module that touches OpenCascade, and only inside functions, so importing it,
or anything of the 2D export, stays fast and works without cadquery.

Both writers put every number on a fixed grid (:data:`LENGTH_DECIMALS`, :data:`DIRECTION_DECIMALS`),
so with ``reproducible=True`` (fixed time stamp, empty author) the bytes do not depend on the
machine's numpy, BLAS or OpenCascade build.
"""
from __future__ import annotations

import os
import re
import time
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from ..errors import DesignError, ExportError
from ..fabrication.labels import face_label_texts
from ..fabrication.materials import load_material
from ..fabrication.plate_interference import interference
from ..fabrication.plate_joints import square_setbacks
from ..fabrication.plates import HEX_EDGES, HEX_FACES
from ..fabrication.sheets import hinge_plan
from ..fabrication.thicken import thicken
from .atomic import atomic_path

FILES = {"folded": "folded.step", "flat": "flat.step", "fused": "fused.step"}
_TIMESTAMP = "2000-01-01T00:00:00"
# Every number written lies on a fixed decimal grid, so the last-ulp differences of the
# arithmetic before it (numpy/BLAS builds, OpenCascade's own) do not reach the file and
# reproducible output is the same bytes on every machine. Lengths to 1e-9 mm; unit vectors to
# 1e-12, so a direction moves a point 1e-9 mm at 1 m, far inside the 1e-7 mm model tolerance.
LENGTH_DECIMALS = 9
DIRECTION_DECIMALS = 12


def _loop_edges(loops):
    """Per face loop of the plate hexahedron: (index in HEX_EDGES, forward) of its edges."""
    index = {e: i for i, e in enumerate(HEX_EDGES)}
    out = []
    for loop in loops:
        row = []
        for a, b in zip(loop, loop[1:] + loop[:1], strict=True):
            row.append((index[(a, b)], True) if (a, b) in index else (index[(b, a)], False))
        out.append(tuple(row))
    return tuple(out)


_FACE_EDGES = {1: _loop_edges(HEX_FACES), -1: _loop_edges(tuple(loop[::-1] for loop in HEX_FACES))}


def _on_grid(x, decimals: int) -> np.ndarray:
    """``x`` rounded to ``decimals`` decimal places, with -0.0 made 0.0."""
    return np.round(np.asarray(x, dtype=np.float64), decimals) + 0.0


def _unit_on_grid(x, axis: int = -1) -> np.ndarray:
    return _on_grid(x / np.linalg.norm(x, axis=axis, keepdims=True), DIRECTION_DECIMALS)


def plates_on_grid(plates):
    """``plates`` with corners on the length grid and plane normals on the direction grid."""
    return replace(plates, vertices=_on_grid(plates.vertices, LENGTH_DECIMALS),
                   normals=_on_grid(plates.normals, DIRECTION_DECIMALS))


def _occ():
    """The OCP names used here (ImportError -> ExportError with the install hint)."""
    try:
        from OCP import (APIHeaderSection, BRep, BRepAlgoAPI, BRepCheck, BRepGProp, Geom, GProp, Interface, Message,
                         STEPConstruct, STEPControl, TCollection, TopAbs, TopExp, TopoDS, TopTools, gp, IFSelect,
                         ShapeUpgrade, BOPAlgo)
    except ImportError as exc:
        raise ExportError(f"STEP export needs OpenCascade's Python bindings ({exc.name} missing); "
                          "install them with: pip install 'kirigami_fab[step]'") from None
    for printer in Message.Message.DefaultMessenger_s().Printers():
        printer.SetTraceLevel(Message.Message_Gravity.Message_Fail)
    return SimpleNamespace(APIHeaderSection=APIHeaderSection, BRep=BRep, BRepAlgoAPI=BRepAlgoAPI, BRepCheck=BRepCheck,
                           BRepGProp=BRepGProp, Geom=Geom, GProp=GProp, Interface=Interface, STEPConstruct=STEPConstruct,
                           STEPControl=STEPControl, TCollection=TCollection, TopAbs=TopAbs, TopExp=TopExp,
                           TopoDS=TopoDS, TopTools=TopTools, gp=gp, IFSelect=IFSelect, ShapeUpgrade=ShapeUpgrade,
                           BOPAlgo=BOPAlgo)


# ------------------------------------------------------------------------------------------------
# solids
# ------------------------------------------------------------------------------------------------
def plate_solids(plates, tolerance: float = 1e-7) -> list:
    """One ``TopoDS_Solid`` per plate (exact planar B-rep, outward faces, shared edges)."""
    occ = _occ()
    gp, Geom, TopoDS, TopAbs = occ.gp, occ.Geom, occ.TopoDS, occ.TopAbs
    builder = occ.BRep.BRep_Builder()
    forward, reversed_ = TopAbs.TopAbs_FORWARD, TopAbs.TopAbs_REVERSED
    plates = plates_on_grid(plates)
    v = np.asarray(plates.vertices)
    a = v[:, [e[0] for e in HEX_EDGES]]
    d = v[:, [e[1] for e in HEX_EDGES]] - a
    length = np.linalg.norm(d, axis=2)
    d = d / np.where(length > 0, length, 1.0)[..., None]
    normals = np.asarray(plates.normals)                         # rows: membrane, far, sides 0..3
    points = v[:, [loop[0] for loop in HEX_FACES]]
    face_edges = _FACE_EDGES[int(plates.sign)]
    collapsed = np.asarray(plates.collapsed).any(axis=1)
    V, A, D, L, N, Q = (x.tolist() for x in (v, a, d, length, normals, points))
    solids = []
    for i in range(len(v)):
        if collapsed[i]:
            solids.append(_generic_solid(occ, builder, *plates.polygons(i), tolerance))
            continue
        vertices = []
        for p in V[i]:
            vert = TopoDS.TopoDS_Vertex()
            builder.MakeVertex(vert, gp.gp_Pnt(*p), tolerance)
            vertices.append(vert)
        edges = []
        for k, (s, e) in enumerate(HEX_EDGES):
            edge = TopoDS.TopoDS_Edge()
            builder.MakeEdge(edge, Geom.Geom_Line(gp.gp_Pnt(*A[i][k]), gp.gp_Dir(*D[i][k])), tolerance)
            builder.Add(edge, vertices[s].Oriented(forward))
            builder.Add(edge, vertices[e].Oriented(reversed_))
            builder.Range(edge, 0.0, L[i][k])
            edges.append(edge)
        shell = TopoDS.TopoDS_Shell()
        builder.MakeShell(shell)
        for f, loop in enumerate(face_edges):
            wire = TopoDS.TopoDS_Wire()
            builder.MakeWire(wire)
            for k, fwd in loop:
                builder.Add(wire, edges[k] if fwd else edges[k].Reversed())
            wire.Closed(True)
            face = TopoDS.TopoDS_Face()
            builder.MakeFace(face, Geom.Geom_Plane(gp.gp_Pnt(*Q[i][f]), gp.gp_Dir(*N[i][f])), tolerance)
            builder.Add(face, wire)
            builder.Add(shell, face)
        solids.append(_closed_solid(occ, builder, shell))
    return solids


def _generic_solid(occ, builder, points, loops, tolerance):
    """A solid from distinct corners and outward loops (plates with a collapsed edge)."""
    gp, Geom, TopoDS, TopAbs = occ.gp, occ.Geom, occ.TopoDS, occ.TopAbs
    vertices = []
    for p in points.tolist():
        vert = TopoDS.TopoDS_Vertex()
        builder.MakeVertex(vert, gp.gp_Pnt(*p), tolerance)
        vertices.append(vert)
    edges = {}
    shell = TopoDS.TopoDS_Shell()
    builder.MakeShell(shell)
    for loop in loops:
        wire = TopoDS.TopoDS_Wire()
        builder.MakeWire(wire)
        for s, e in zip(loop, loop[1:] + loop[:1], strict=True):
            key = (min(s, e), max(s, e))
            if key not in edges:
                origin, direction = points[key[0]], points[key[1]] - points[key[0]]
                length = float(np.linalg.norm(direction))
                edge = TopoDS.TopoDS_Edge()
                builder.MakeEdge(edge, Geom.Geom_Line(gp.gp_Pnt(*origin.tolist()),
                                                      gp.gp_Dir(*(direction / length).tolist())), tolerance)
                builder.Add(edge, vertices[key[0]].Oriented(TopAbs.TopAbs_FORWARD))
                builder.Add(edge, vertices[key[1]].Oriented(TopAbs.TopAbs_REVERSED))
                builder.Range(edge, 0.0, length)
                edges[key] = edge
            builder.Add(wire, edges[key] if s < e else edges[key].Reversed())
        wire.Closed(True)
        p = points[loop]
        normal = _unit_on_grid(np.cross(p - p.mean(axis=0), np.roll(p, -1, axis=0) - p.mean(axis=0)).sum(axis=0))
        face = TopoDS.TopoDS_Face()
        builder.MakeFace(face, Geom.Geom_Plane(gp.gp_Pnt(*p[0].tolist()), gp.gp_Dir(*normal.tolist())), tolerance)
        builder.Add(face, wire)
        builder.Add(shell, face)
    return _closed_solid(occ, builder, shell)


def _closed_solid(occ, builder, shell):
    """Close a shell of outward faces and make it the one shell of a solid."""
    shell.Closed(True)
    solid = occ.TopoDS.TopoDS_Solid()
    builder.MakeSolid(solid)
    builder.Add(solid, shell)
    return solid


def fuse_solids(solids):
    """One shape from all solids (glued along the shared mitre faces, same-domain faces merged)."""
    occ = _occ()
    if len(solids) == 1:
        return solids[0]
    args = occ.TopTools.TopTools_ListOfShape()
    args.Append(solids[0])
    tools = occ.TopTools.TopTools_ListOfShape()
    for s in solids[1:]:
        tools.Append(s)
    fuse = occ.BRepAlgoAPI.BRepAlgoAPI_Fuse()
    fuse.SetArguments(args)
    fuse.SetTools(tools)
    fuse.SetGlue(occ.BOPAlgo.BOPAlgo_GlueShift)
    fuse.SetRunParallel(True)
    fuse.Build()
    if not fuse.IsDone():
        raise ExportError("fused STEP: OpenCascade could not fuse the plates")
    unify = occ.ShapeUpgrade.ShapeUpgrade_UnifySameDomain(fuse.Shape(), True, True, True)
    unify.Build()
    return unify.Shape()


# ------------------------------------------------------------------------------------------------
# files
# ------------------------------------------------------------------------------------------------
def write_step_file(path, solids, names=None, *, product: str = "kirigami", reproducible: bool = False) -> Path:
    """Write ``solids`` (TopoDS shapes) to ``path`` atomically, each solid named by ``names``."""
    occ = _occ()
    path = Path(path)
    builder = occ.BRep.BRep_Builder()
    compound = occ.TopoDS.TopoDS_Compound()
    builder.MakeCompound(compound)
    for s in solids:
        builder.Add(compound, s)
    writer = occ.STEPControl.STEPControl_Writer()
    static = occ.Interface.Interface_Static
    static.SetIVal_s("write.step.assembly", 0)         # one product, the solids inside it
    static.SetIVal_s("write.surfacecurve.mode", 0)     # no p-curves: planar faces need none
    static.SetCVal_s("write.step.unit", "MM")
    static.SetCVal_s("write.step.product.name", product)
    status = writer.Transfer(compound, occ.STEPControl.STEPControl_AsIs)
    if status != occ.IFSelect.IFSelect_RetDone:
        raise ExportError(f"{path}: OpenCascade could not translate the solids to STEP")
    if names is not None:
        finder = writer.WS().TransferWriter().FinderProcess()
        for solid, name in zip(solids, names, strict=False):
            item = occ.STEPConstruct.STEPConstruct.FindEntity_s(finder, solid)
            if item is not None:
                item.SetName(occ.TCollection.TCollection_HAsciiString(str(name)))
    _name_product(writer.Model(), product)
    header = occ.APIHeaderSection.APIHeaderSection_MakeHeader(writer.Model())
    text = occ.TCollection.TCollection_HAsciiString
    header.SetName(text(path.name))
    header.SetOriginatingSystem(text("kirigami_fab"))
    if reproducible:
        header.SetTimeStamp(text(_TIMESTAMP))
        header.SetAuthorValue(1, text(""))
        header.SetOrganizationValue(1, text(""))
        header.SetPreprocessorVersion(text("Open CASCADE STEP processor"))    # no version number
    with atomic_path(path) as tmp:
        if writer.Write(str(tmp)) != occ.IFSelect.IFSelect_RetDone:
            raise ExportError(f"{path}: cannot write the STEP file")
        data = tmp.read_bytes().decode("latin-1")
        tmp.write_bytes(reals_on_grid(data).encode("latin-1"))
    return path


# a quoted string, the start of an entity instance (with its type name, none for a complex one),
# or a REAL (digits, a point, an optional exponent; never part of an #id or a name)
_STEP_TOKEN = re.compile(r"'(?:[^']|'')*'|#\d+\s*=\s*([A-Z_][A-Z0-9_]*)?|(?<![#\w.])[+-]?\d+\.\d*(?:E[+-]?\d+)?")


def reals_on_grid(text: str) -> str:
    """STEP text with every REAL of its DATA section rounded to the grid.

    The components of a DIRECTION go to the direction grid, every other REAL to the length grid, as
    OpenCascade computes some values itself (plane axes, normalised directions) in build-dependent ulps.
    """
    start = text.find("\nDATA;")
    if start < 0:
        return text
    entity = ""

    def token(match):
        nonlocal entity
        value = match.group(0)
        if value[0] == "'":
            return value
        if value[0] == "#":
            entity = match.group(1) or ""
            return value
        decimals = DIRECTION_DECIMALS if entity == "DIRECTION" else LENGTH_DECIMALS
        return _real(round(float(value), decimals) + 0.0)

    return text[:start] + _STEP_TOKEN.sub(token, text[start:])


# ------------------------------------------------------------------------------------------------
# native writer: the plates' B-rep as AP214 text, entity for entity as OpenCascade writes it
# ------------------------------------------------------------------------------------------------
def _real(x: float) -> str:
    """A STEP REAL: shortest round-trip decimal, always with a decimal point."""
    text = repr(float(x)).upper()
    if "E" in text:
        mantissa, exponent = text.split("E")
        return (mantissa if "." in mantissa else mantissa + ".") + "E" + exponent
    return text if "." in text else text + "."


def _string(text: str) -> str:
    text = str(text).encode("ascii", "replace").decode("ascii")
    return "'" + text.replace("'", "''").replace("\\", "\\\\") + "'"


def _triple(v) -> str:
    return f"({_real(v[0])},{_real(v[1])},{_real(v[2])})"


def _triples(array: np.ndarray) -> list:
    """'(x,y,z)' strings for the rows of (..., 3) ``array``, flattened (fast path of :func:`_real`)."""
    flat = [r if "e" not in r else _real(float(r)) for r in map(repr, np.asarray(array, dtype=float).ravel().tolist())]
    flat = [r if "." in r or "E" in r else r + "." for r in flat]
    return [f"({flat[i]},{flat[i + 1]},{flat[i + 2]})" for i in range(0, len(flat), 3)]


def _plate_lines(out: list, start: int, points, loops, edge_dir, planes) -> tuple[int, int]:
    """Append the entities of one plate; return (its MANIFOLD_SOLID_BREP id, next free id).

    points: '(x,y,z)' per corner; edge_dir: {(a, b) a < b: '(dx,dy,dz)'}; planes: per loop
    ('(normal)', '(reference direction)').
    """
    n = start
    cp, vp = [], []
    for p in points:
        cp.append(n)
        vp.append(n + 1)
        out.append(f"#{n} = CARTESIAN_POINT('',{p});\n#{n + 1} = VERTEX_POINT('',#{n});\n")
        n += 2
    edges = {}
    face_ids = []
    for loop, (normal, ref) in zip(loops, planes, strict=False):
        oriented = []
        for a, b in zip(loop, loop[1:] + loop[:1], strict=True):
            key = (a, b) if a < b else (b, a)
            edge = edges.get(key)
            if edge is None:
                out.append(f"#{n} = DIRECTION('',{edge_dir[key]});\n#{n + 1} = VECTOR('',#{n},1.);\n"
                           f"#{n + 2} = LINE('',#{cp[key[0]]},#{n + 1});\n"
                           f"#{n + 3} = EDGE_CURVE('',#{vp[key[0]]},#{vp[key[1]]},#{n + 2},.T.);\n")
                edge = edges[key] = n + 3
                n += 4
            out.append(f"#{n} = ORIENTED_EDGE('',*,*,#{edge},{'.T.' if a < b else '.F.'});\n")
            oriented.append(n)
            n += 1
        out.append(f"#{n} = EDGE_LOOP('',({','.join(f'#{k}' for k in oriented)}));\n"
                   f"#{n + 1} = FACE_BOUND('',#{n},.T.);\n"
                   f"#{n + 2} = DIRECTION('',{normal});\n#{n + 3} = DIRECTION('',{ref});\n"
                   f"#{n + 4} = AXIS2_PLACEMENT_3D('',#{cp[loop[0]]},#{n + 2},#{n + 3});\n"
                   f"#{n + 5} = PLANE('',#{n + 4});\n#{n + 6} = ADVANCED_FACE('',(#{n + 1}),#{n + 5},.T.);\n")
        face_ids.append(n + 6)
        n += 7
    out.append(f"#{n} = CLOSED_SHELL('',({','.join(f'#{k}' for k in face_ids)}));\n")
    return n + 1, n + 2          # the solid entity is written by the caller (it carries the name)


_HEX_KEYS = tuple(sorted({(min(a, b), max(a, b)) for a, b in HEX_EDGES}))


def _hex_strings(plates, index: np.ndarray):
    """Pre-formatted corners, edge directions and planes of the regular (uncollapsed) plates."""
    v = np.asarray(plates.vertices)[index]
    keys = np.array(_HEX_KEYS)
    d = _unit_on_grid(v[:, keys[:, 1]] - v[:, keys[:, 0]])
    loops = [list(loop) if plates.sign > 0 else list(loop[::-1]) for loop in HEX_FACES]
    normal = np.asarray(plates.normals)[index]                   # rows 0..5 match HEX_FACES
    first = np.array([loop[0] for loop in loops])
    second = np.array([loop[1] for loop in loops])
    edge = v[:, second] - v[:, first]
    ref = _unit_on_grid(edge - np.einsum("pfj,pfj->pf", edge, normal)[..., None] * normal)
    return loops, _triples(v), _triples(d), _triples(normal), _triples(ref)


def _generic_strings(plates, i):
    points, loops, rows = plates.faces_of(i)
    keys = sorted({(min(a, b), max(a, b)) for loop in loops for a, b in zip(loop, loop[1:] + loop[:1], strict=True)})
    k = np.array(keys)
    d = _unit_on_grid(points[k[:, 1]] - points[k[:, 0]])
    normal = np.asarray(plates.normals)[i, rows]
    edge = np.array([points[loop[1]] - points[loop[0]] for loop in loops])
    ref = _unit_on_grid(edge - np.einsum("fj,fj->f", edge, normal)[:, None] * normal)
    return (_triples(points), loops, dict(zip(keys, _triples(d), strict=True)), list(zip(_triples(normal), _triples(ref), strict=True)))


def write_plates_step(path, plates, *, product: str = "kirigami", reproducible: bool = False) -> Path:
    """Write the plates as a STEP AP214 file directly (no OpenCascade needed), atomically.

    The same entities OpenCascade's writer produces for these solids (one product, a
    MANIFOLD_SOLID_BREP per plate named by its label, planar ADVANCED_FACEs on the plates' exact
    planes, one LINE per edge), about ten times faster for large designs.
    """
    path = Path(path)
    plates = plates_on_grid(plates)
    stamp = _TIMESTAMP if reproducible else time.strftime("%Y-%m-%dT%H:%M:%S")
    head = (
        "ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION(('kirigami_fab thick plates'),'2;1');\n"
        f"FILE_NAME({_string(path.name)},'{stamp}',(''),(''),'kirigami_fab','kirigami_fab','Unknown');\n"
        "FILE_SCHEMA(('AUTOMOTIVE_DESIGN { 1 0 10303 214 1 1 1 1 }'));\nENDSEC;\nDATA;\n"
        "#1 = APPLICATION_PROTOCOL_DEFINITION('international standard','automotive_design',2000,#2);\n"
        "#2 = APPLICATION_CONTEXT('core data for automotive mechanical design processes');\n"
        "#3 = SHAPE_DEFINITION_REPRESENTATION(#4,#10);\n#4 = PRODUCT_DEFINITION_SHAPE('','',#5);\n"
        "#5 = PRODUCT_DEFINITION('design','',#6,#9);\n#6 = PRODUCT_DEFINITION_FORMATION('','',#7);\n"
        f"#7 = PRODUCT({_string(product)},{_string(product)},'',(#8));\n"
        "#8 = PRODUCT_CONTEXT('',#2,'mechanical');\n#9 = PRODUCT_DEFINITION_CONTEXT('part definition',#2,'design');\n"
    )
    body = ["#11 = CARTESIAN_POINT('',(0.,0.,0.));\n#12 = DIRECTION('',(0.,0.,1.));\n"
            "#13 = DIRECTION('',(1.,0.,0.));\n#14 = AXIS2_PLACEMENT_3D('',#11,#12,#13);\n"]
    items = [14]
    n = 15
    collapsed = np.asarray(plates.collapsed).any(axis=1)
    regular = np.flatnonzero(~collapsed)
    slot = np.full(len(plates), -1)
    slot[regular] = np.arange(len(regular))
    hex_loops, hex_pts, hex_dirs, hex_normals, hex_refs = _hex_strings(plates, regular)
    n_keys = len(_HEX_KEYS)
    for i in range(len(plates)):
        j = slot[i]
        if j >= 0:
            args = (hex_pts[8 * j:8 * j + 8], hex_loops, dict(zip(_HEX_KEYS, hex_dirs[n_keys * j:n_keys * (j + 1)], strict=True)),
                    list(zip(hex_normals[6 * j:6 * j + 6], hex_refs[6 * j:6 * j + 6], strict=True)))
        else:
            args = _generic_strings(plates, i)
        solid, n = _plate_lines(body, n, *args)
        body.append(f"#{solid} = MANIFOLD_SOLID_BREP({_string(plates.labels[i])},#{solid - 1});\n")
        items.append(solid)
    ctx = n
    body.append(
        f"#{ctx} = ( GEOMETRIC_REPRESENTATION_CONTEXT(3) GLOBAL_UNCERTAINTY_ASSIGNED_CONTEXT((#{ctx + 4})) "
        f"GLOBAL_UNIT_ASSIGNED_CONTEXT((#{ctx + 1},#{ctx + 2},#{ctx + 3})) REPRESENTATION_CONTEXT("
        "'Context #1','3D Context with UNIT and UNCERTAINTY') );\n"
        f"#{ctx + 1} = ( LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.) );\n"
        f"#{ctx + 2} = ( NAMED_UNIT(*) PLANE_ANGLE_UNIT() SI_UNIT($,.RADIAN.) );\n"
        f"#{ctx + 3} = ( NAMED_UNIT(*) SI_UNIT($,.STERADIAN.) SOLID_ANGLE_UNIT() );\n"
        f"#{ctx + 4} = UNCERTAINTY_MEASURE_WITH_UNIT(LENGTH_MEASURE(1.E-07),#{ctx + 1},"
        "'distance_accuracy_value','confusion accuracy');\n"
        f"#{ctx + 5} = PRODUCT_RELATED_PRODUCT_CATEGORY('part',$,(#7));\nENDSEC;\nEND-ISO-10303-21;\n")
    shape_rep = f"#10 = SHAPE_REPRESENTATION('',({','.join(f'#{k}' for k in items)}),#{ctx});\n"
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="ascii", newline="\n") as handle:
            handle.write(head)
            handle.write(shape_rep)
            handle.write("".join(body))
    return path


def _name_product(model, product: str) -> None:
    """Give the file's PRODUCT exactly ``product`` (OpenCascade appends a per-process counter)."""
    from OCP.StepBasic import StepBasic_Product
    from OCP.TCollection import TCollection_HAsciiString

    for i in range(1, min(model.NbEntities(), 64) + 1):
        entity = model.Value(i)
        if isinstance(entity, StepBasic_Product):
            entity.SetName(TCollection_HAsciiString(product))
            entity.SetId(TCollection_HAsciiString(product))
            return


def read_step(path) -> list:
    """The solids of a STEP file, in file order (OCP's STEPControl_Reader)."""
    occ = _occ()
    reader = occ.STEPControl.STEPControl_Reader()
    if reader.ReadFile(str(path)) != occ.IFSelect.IFSelect_RetDone:
        raise ExportError(f"{path}: not a readable STEP file")
    reader.TransferRoots()
    shape = reader.OneShape()
    explorer = occ.TopExp.TopExp_Explorer(shape, occ.TopAbs.TopAbs_SOLID)
    solids = []
    while explorer.More():
        solids.append(occ.TopoDS.TopoDS.Solid(explorer.Current()))
        explorer.Next()
    return solids


def solid_report(solids) -> dict:
    """Validity (BRepCheck), volumes and bounding box of OCC solids."""
    occ = _occ()
    from OCP.Bnd import Bnd_Box
    from OCP.BRepBndLib import BRepBndLib

    valid, volumes = [], []
    box = Bnd_Box()
    for s in solids:
        valid.append(bool(occ.BRepCheck.BRepCheck_Analyzer(s).IsValid()))
        props = occ.GProp.GProp_GProps()
        occ.BRepGProp.BRepGProp.VolumeProperties_s(s, props)
        volumes.append(props.Mass())
        BRepBndLib.Add_s(s, box, False)
    bounds = np.array(box.Get()).reshape(2, 3) if solids else np.zeros((2, 3))
    return {"valid": np.array(valid, dtype=bool), "volumes": np.array(volumes), "bounds": bounds}


# ------------------------------------------------------------------------------------------------
# the export
# ------------------------------------------------------------------------------------------------
def _material(material_or_thickness):
    """(material or None, thickness) from a Material, a preset name/path, or a number."""
    if isinstance(material_or_thickness, (int, float, np.floating, np.integer)) and not isinstance(material_or_thickness, bool):
        return None, float(material_or_thickness)
    if hasattr(material_or_thickness, "thickness"):
        return material_or_thickness, float(material_or_thickness.thickness)
    if isinstance(material_or_thickness, (str, os.PathLike)):
        material = load_material(material_or_thickness)
        return material, float(material.thickness)
    raise DesignError(f"STEP export: expected a material or a thickness in mm, got {material_or_thickness!r}")


def _hinges(result, material):
    """(membrane side or None, per-edge hinge gaps or None) from the fabrication layer."""
    if material is None or getattr(material.fold, "method", None) != "membrane":
        return None, None
    plan = hinge_plan(result, material)
    return plan["side"], np.asarray(plan["gap"], dtype=np.float64)


def _labels(result):
    texts, _ = face_label_texts(result.topology)
    return texts if len(set(texts)) == len(texts) else None


def write_step(result, material_or_thickness, out_dir, *, fused: bool = False, side: str | None = None,
               joint: str | None = None, seams: str = "square", gaps=None, corner_relief: bool = False, labels=None,
               reproducible: bool = False,
               check: bool = True, worst_pairs: int = 10, writer: str = "native", progress=None) -> dict:
    """Write ``folded.step`` and ``flat.step`` (and ``fused.step`` if ``fused``) into ``out_dir``.

    material_or_thickness  a Material, a preset name or TOML path, or a thickness in mm
    side      "outside" (material along M's face normals, the +z side of M-bar) or "inside";
              default: opposite the membrane for membrane-hinge materials, else "outside"
    joint     "mitre" (plates meet on the folds' bisector planes) or "square" (as a laser cuts
              them, set back by the material's hinge gaps); default: "square" for membrane
              hinges, "mitre" otherwise
    seams     "square" or "mitre" for the cut edges that close up in M (box corners), see
              :func:`~kirigami_fab.fabrication.thicken.thicken`
    gaps      hinge gaps of square joints (mm, a number or one per edge); default: the material's
              (membrane hinges), else the pivot gaps of ``square_setbacks``
    corner_relief  with square joints, also set the square ends at box corners back as far as
              :func:`~kirigami_fab.fabrication.plate_joints.square_setbacks` says they need (the
              manifest reports that amount either way); without a membrane material the fold
              gaps of square joints are the pivot gaps from the same function
    labels    one name per face of M (default: the sheets' labels, else "F<face>")
    progress  called as ``progress(stage: str, fraction: float)``
    check     run the interference check on the folded plates (for the manifest)
    writer    "native": the plates' B-rep written directly (fast, needs no OpenCascade);
              "occ": built and written with OpenCascade (the fused solid always is)

    Returns the manifest entry: files, material, plate counts, skipped faces, volumes, bounds and
    the interference of the folded plates.
    """
    if writer not in ("native", "occ"):
        raise DesignError(f"unknown STEP writer {writer!r}; expected native or occ")
    start = time.perf_counter()
    material, thickness = _material(material_or_thickness)
    membrane_side, material_gaps = _hinges(result, material)
    if gaps is None:
        gaps = material_gaps
    elif np.ndim(gaps) == 0:
        gaps = np.full(len(result.topology.edges), float(gaps))
    if side is None:
        side = "inside" if membrane_side == "top" else "outside"
    if joint is None:
        joint = "square" if material_gaps is not None else "mitre"
    if labels is None:
        labels = _labels(result)
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ExportError(f"{out}: cannot create the output folder ({exc.strerror})") from None

    def report(stage, fraction):
        if progress is not None:
            progress(f"STEP {stage}", fraction)

    report("plates", 0.0)
    needed_gaps, needed_setbacks = square_setbacks(result, thickness, side=side)
    if joint == "square" and gaps is None:
        gaps = needed_gaps
    model = thicken(result, thickness, side=side, joint=joint, seams=seams, gaps=gaps if joint == "square" else None,
                    cut_setbacks=needed_setbacks if joint == "square" and corner_relief else None, labels=labels)
    timings = {"plates": time.perf_counter() - start}
    files = {}
    written = []
    complete = False
    try:
        for state, plates in (("folded", model.folded), ("flat", model.flat)):
            report(state, 0.3 if state == "folded" else 0.6)
            t0 = time.perf_counter()
            path = out / FILES[state]
            if writer == "native":
                write_plates_step(path, plates, product=f"kirigami {state}", reproducible=reproducible)
            else:
                write_step_file(path, plate_solids(plates), plates.labels, product=f"kirigami {state}",
                                reproducible=reproducible)
            written.append(path)
            files[state] = path.name
            timings[state] = time.perf_counter() - t0
        if fused:
            report("fused", 0.8)
            t0 = time.perf_counter()
            shape = fuse_solids(plate_solids(model.folded))
            written.append(write_step_file(out / FILES["fused"], [shape], ["fused"], product="kirigami fused",
                                           reproducible=reproducible))
            files["fused"] = FILES["fused"]
            timings["fused"] = time.perf_counter() - t0
        complete = True
    finally:
        if not complete:                     # all or nothing, Ctrl-C included
            for path in written:
                path.unlink(missing_ok=True)
    files = {k: files[k] for k in FILES if k in files}
    entry = {
        "files": files,
        "material": getattr(material, "name", None),
        "thickness": thickness,
        "side": side,
        "joint": joint,
        "seams": seams,
        "membrane_side": membrane_side,
        "max_hinge_gap": float(np.max(gaps)) if joint == "square" and gaps is not None and len(gaps) else 0.0,
        "square_cut_needs": {"max_fold_gap": float(needed_gaps.max()) if len(needed_gaps) else 0.0,
                             "max_corner_setback": float(needed_setbacks.max()) if len(needed_setbacks) else 0.0,
                             "corner_relief_applied": bool(joint == "square" and corner_relief)},
        "plates": len(model.folded),
        "faces": int(result.topology.n_faces),
        "skipped_faces": {str(k): v for k, v in sorted(model.skipped.items())},
        "volume_folded": model.folded.volume,
        "volume_flat": model.flat.volume,
        "bounds_folded": model.folded.bounds.tolist(),
        "bounds_flat": model.flat.bounds.tolist(),
        "labels": {name: int(face) for name, face in zip(model.folded.labels, model.folded.face, strict=True)},
    }
    if check:
        report("interference", 0.9)
        t0 = time.perf_counter()
        entry["interference"] = interference(model.folded, worst=worst_pairs).as_dict()
        timings["interference"] = time.perf_counter() - t0
    if not reproducible:
        entry["seconds"] = {k: round(v, 3) for k, v in timings.items()}
    return entry
