"""STEP export of the thick model: one named solid per face, folded (on M) and flat (on M-bar).

This is the only module that touches OpenCascade (through OCP, the kernel cadquery ships:
``pip install kirigami_fab[step]``), and it imports it inside the functions, so importing this
module, or anything of the 2D export, stays fast and works without cadquery.

The plates come from :mod:`kirigami_fab.fabrication.thicken`. Each is built as an exact B-rep
(planar faces on the plates' own planes, shared edges, one closed shell) and written as a
``MANIFOLD_SOLID_BREP`` named by its face label, all in one product per file.
"""
from __future__ import annotations

import os
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from ..errors import DesignError, ExportError, KirigamiError
from .atomic import atomic_path

FILES = {"folded": "folded.step", "flat": "flat.step", "fused": "fused.step"}
_TIMESTAMP = "2000-01-01T00:00:00"

# hexahedron of a plate (see thicken.Plates): 12 edges, 6 faces as loops of (edge, forward)
_EDGES = ((0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4), (0, 4), (1, 5), (2, 6), (3, 7))
_LOOPS_POS = ((3, 2, 1, 0), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7))


def _loop_edges(loops):
    index = {e: i for i, e in enumerate(_EDGES)}
    out = []
    for loop in loops:
        row = []
        for a, b in zip(loop, loop[1:] + loop[:1]):
            row.append((index[(a, b)], True) if (a, b) in index else (index[(b, a)], False))
        out.append(tuple(row))
    return tuple(out)


_FACE_EDGES = {1: _loop_edges(_LOOPS_POS), -1: _loop_edges(tuple(loop[::-1] for loop in _LOOPS_POS))}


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
    return SimpleNamespace(**{k: v for k, v in locals().items() if k != "printer"})


# ------------------------------------------------------------------------------------------------
# solids
# ------------------------------------------------------------------------------------------------
def plate_solids(plates, tolerance: float = 1e-7) -> list:
    """One ``TopoDS_Solid`` per plate (exact planar B-rep, outward faces, shared edges)."""
    occ = _occ()
    gp, Geom, TopoDS, TopAbs = occ.gp, occ.Geom, occ.TopoDS, occ.TopAbs
    builder = occ.BRep.BRep_Builder()
    forward, reversed_ = TopAbs.TopAbs_FORWARD, TopAbs.TopAbs_REVERSED
    v = np.asarray(plates.vertices)
    a = v[:, [e[0] for e in _EDGES]]
    d = v[:, [e[1] for e in _EDGES]] - a
    length = np.linalg.norm(d, axis=2)
    d = d / np.where(length > 0, length, 1.0)[..., None]
    normals = np.asarray(plates.normals)                         # rows: membrane, far, sides 0..3
    points = v[:, [loop[0] for loop in _LOOPS_POS]]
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
        for k, (s, e) in enumerate(_EDGES):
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
        shell.Closed(True)
        solid = TopoDS.TopoDS_Solid()
        builder.MakeSolid(solid)
        builder.Add(solid, shell)
        solids.append(solid)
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
        for s, e in zip(loop, loop[1:] + loop[:1]):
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
        normal = np.cross(p - p.mean(axis=0), np.roll(p, -1, axis=0) - p.mean(axis=0)).sum(axis=0)
        normal /= np.linalg.norm(normal)
        face = TopoDS.TopoDS_Face()
        builder.MakeFace(face, Geom.Geom_Plane(gp.gp_Pnt(*p[0].tolist()), gp.gp_Dir(*normal.tolist())), tolerance)
        builder.Add(face, wire)
        builder.Add(shell, face)
    shell.Closed(True)
    solid = TopoDS.TopoDS_Solid()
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
        for solid, name in zip(solids, names):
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
    with atomic_path(path) as tmp:
        if writer.Write(str(tmp)) != occ.IFSelect.IFSelect_RetDone:
            raise ExportError(f"{path}: cannot write the STEP file")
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
def _child_main(plates, path, reproducible, conn):
    try:
        write_step_file(path, plate_solids(plates), plates.labels, product="kirigami flat", reproducible=reproducible)
    except BaseException as exc:          # reported to the parent, which raises it
        conn.send(f"{type(exc).__name__}: {exc}")
        conn.close()
        os._exit(1)
    conn.send("")
    conn.close()
    os._exit(0)


def _start_child(plates, path, reproducible):
    """Write ``plates`` to ``path`` in a forked process (None where fork is unavailable)."""
    import multiprocessing

    if "fork" not in multiprocessing.get_all_start_methods():
        return None
    ctx = multiprocessing.get_context("fork")
    parent, child = ctx.Pipe(duplex=False)
    process = ctx.Process(target=_child_main, args=(plates, path, reproducible, child), daemon=True)
    process.start()
    child.close()
    return process, parent


def _join_child(child):
    process, conn = child
    message = conn.recv() if conn.poll(None) else ""
    process.join()
    if process.exitcode != 0:
        raise ExportError(f"flat STEP: the writer process failed ({message or f'exit code {process.exitcode}'})")


def _material(material_or_thickness):
    """(material or None, thickness) from a Material, a preset name/path, or a number."""
    if isinstance(material_or_thickness, (int, float, np.floating, np.integer)) and not isinstance(material_or_thickness, bool):
        return None, float(material_or_thickness)
    if hasattr(material_or_thickness, "thickness"):
        return material_or_thickness, float(material_or_thickness.thickness)
    if isinstance(material_or_thickness, (str, os.PathLike)):
        from ..fabrication.materials import load_material

        material = load_material(material_or_thickness)
        return material, float(material.thickness)
    raise DesignError(f"STEP export: expected a material or a thickness in mm, got {material_or_thickness!r}")


def _hinges(result, material):
    """(membrane side or None, per-edge hinge gaps or None) from the fabrication layer."""
    if material is None or getattr(material.fold, "method", None) != "membrane":
        return None, None
    from ..fabrication.sheets import hinge_plan

    plan = hinge_plan(result, material)
    return plan["side"], np.asarray(plan["gap"], dtype=np.float64)


def _labels(result):
    try:
        from ..fabrication.labels import face_label_texts
    except ImportError:
        return None
    texts, _ = face_label_texts(result.topology)
    return texts if len(set(texts)) == len(texts) else None


def write_step(result, material_or_thickness, out_dir, *, fused: bool = False, side: str | None = None,
               joint: str | None = None, seams: str = "square", labels=None, reproducible: bool = False,
               check: bool = True, worst_pairs: int = 10, workers: int | None = None, progress=None) -> dict:
    """Write ``folded.step`` and ``flat.step`` (and ``fused.step`` if ``fused``) into ``out_dir``.

    material_or_thickness  a Material, a preset name or TOML path, or a thickness in mm
    side      "outside" (material along M's face normals, the +z side of M-bar) or "inside";
              default: opposite the membrane for membrane-hinge materials, else "outside"
    joint     "mitre" (plates meet on the folds' bisector planes) or "square" (as a laser cuts
              them, set back by the material's hinge gaps); default: "square" for membrane
              hinges, "mitre" otherwise
    seams     "square" or "mitre" for the cut edges that close up in M (box corners)
    labels    one name per face of M (default: the sheets' labels, else "F<face>")
    check     run the interference check on the folded plates (for the manifest)
    workers   2: write flat.step in a forked process while folded.step is written (default when
              the machine has 2 cores or more and the design is large); 1: sequentially

    Returns the manifest entry: files, material, plate counts, skipped faces, volumes, bounds and
    the interference of the folded plates.
    """
    from ..fabrication.thicken import thicken, interference

    start = time.perf_counter()
    material, thickness = _material(material_or_thickness)
    membrane_side, gaps = _hinges(result, material)
    if side is None:
        side = "inside" if membrane_side == "top" else "outside"
    if joint is None:
        joint = "square" if gaps is not None else "mitre"
    if labels is None:
        labels = _labels(result)
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ExportError(f"{out}: cannot create the output folder ({exc.strerror})") from None

    def report(stage):
        if progress is not None:
            progress(stage)

    if workers is None:
        workers = 2 if (os.cpu_count() or 1) >= 2 and result.topology.n_faces >= 1000 else 1
    report("plates")
    model = thicken(result, thickness, side=side, joint=joint, seams=seams, gaps=gaps if joint == "square" else None,
                    labels=labels)
    timings = {"plates": time.perf_counter() - start}
    files = {}
    written = []
    child = None
    try:
        if workers > 1 and len(model.flat) >= 2:
            child = _start_child(model.flat, out / FILES["flat"], reproducible)
        for state, plates in (("folded", model.folded), ("flat", model.flat)):
            if state == "flat" and child is not None:
                report("flat (waiting)")
                t0 = time.perf_counter()
                _join_child(child)
                child = None
                written.append(out / FILES["flat"])
                files["flat"] = FILES["flat"]
                timings["flat (wait)"] = time.perf_counter() - t0
                continue
            report(state)
            t0 = time.perf_counter()
            solids = plate_solids(plates)
            path = write_step_file(out / FILES[state], solids, plates.labels, product=f"kirigami {state}",
                                   reproducible=reproducible)
            written.append(path)
            files[state] = path.name
            timings[state] = time.perf_counter() - t0
            if state == "folded" and fused:
                report("fused")
                t0 = time.perf_counter()
                shape = fuse_solids(solids)
                written.append(write_step_file(out / FILES["fused"], [shape], ["fused"], product="kirigami fused",
                                               reproducible=reproducible))
                files["fused"] = FILES["fused"]
                timings["fused"] = time.perf_counter() - t0
    except BaseException:
        if child is not None:
            child[0].terminate()
            child[0].join()
            written.append(out / FILES["flat"])
        for path in written:                 # all or nothing
            path.unlink(missing_ok=True)
        raise
    files = {k: files[k] for k in FILES if k in files}
    entry = {
        "files": files,
        "material": getattr(material, "name", None),
        "thickness": thickness,
        "side": side,
        "joint": joint,
        "seams": seams,
        "membrane_side": membrane_side,
        "max_hinge_gap": float(gaps.max()) if gaps is not None and len(gaps) else 0.0,
        "plates": len(model.folded),
        "faces": int(result.topology.n_faces),
        "skipped_faces": {str(k): v for k, v in sorted(model.skipped.items())},
        "volume_folded": model.folded.volume,
        "volume_flat": model.flat.volume,
        "bounds_folded": model.folded.bounds.tolist(),
        "bounds_flat": model.flat.bounds.tolist(),
        "labels": {name: int(face) for name, face in zip(model.folded.labels, model.folded.face)},
    }
    if check:
        report("interference")
        t0 = time.perf_counter()
        entry["interference"] = interference(model.folded, worst=worst_pairs).as_dict()
        timings["interference"] = time.perf_counter() - t0
    if not reproducible:
        entry["seconds"] = {k: round(v, 3) for k, v in timings.items()}
    return entry
