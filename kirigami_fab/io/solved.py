"""The solve output folder: M.obj, Mbar.obj, B.obj, Bbar.obj, report.json (and preview.png)."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import DesignError, ExportError
from ..mesh.quadmesh import QuadMesh
from ..result import KirigamiResult, Metrics
from ..kinds import build_topology
from .atomic import write_text
from .obj import format_obj, parse_obj


def report_dict(result: KirigamiResult) -> dict:
    t = result.topology
    return {
        "type": result.kind,
        "converged": bool(result.converged),
        "failed": list(result.failed),
        "iterations": int(result.iterations),
        "seconds": round(float(result.seconds), 4),
        "metrics": result.metrics.as_dict(),
        "counts": {"base_vertices": t.n_base_vertices, "base_faces": t.n_base_faces, "vertices": t.n_vertices,
                   "faces": t.n_faces, "closing_pairs": int(len(t.closing_pairs)), "holes": len(t.holes)},
        "closing_pairs": t.closing_pairs.tolist(),
        "base_vertex": t.base_vertex.tolist(),
        "face_kind": t.face_kind_names,
        "face_base": t.face_base.tolist(),
        "parameters": result.parameters,
        "history": [float(c) for c in result.history],
        **_kind_fields(result),
    }


def _kind_fields(result: KirigamiResult) -> dict:
    """Fields of the further kinds: the Gauss curvature read off the unfolding (C, support)."""
    from ..geometry.curvature import curvature_report

    curvature = curvature_report(result)
    return {} if curvature is None else {"gauss_curvature": curvature}


def write_solved(result: KirigamiResult, out_dir, *, preview: bool = True, report: bool = True) -> list[Path]:
    """Write the solve outputs into ``out_dir`` (created), each file atomically (``report``:
    also report.html, :mod:`kirigami_fab.io.report_html`)."""
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ExportError(f"{out}: cannot create the output folder ({exc.strerror})") from None
    faces = result.faces
    header = f"kirigami_fab {result.kind} kirigami"
    files = {
        "M.obj": format_obj(result.M, faces, header + ": folded M"),
        "Mbar.obj": format_obj(result.Mbar, faces, header + ": unfolding M-bar (z = 0)"),
        "B.obj": format_obj(result.B, result.base.faces, header + ": optimised base mesh B"),
        "Bbar.obj": format_obj(result.Bbar, result.base.faces, header + ": base mesh correspondence B-bar"),
        "report.json": json.dumps(report_dict(result), indent=1) + "\n",
    }
    written = []
    for name, text in files.items():
        write_text(out / name, text)
        written.append(out / name)
    if preview:
        from ..preview import save_preview

        save_preview(result, out / "preview.png")
        written.append(out / "preview.png")
        if "gauss_curvature" in _kind_fields(result):
            from ..preview import save_curvature_preview

            save_curvature_preview(result, out / "curvature.png")
            written.append(out / "curvature.png")
    if report:
        from .report_html import REPORT_HTML, write_report_html

        written.append(write_report_html(out / REPORT_HTML, result))
    return written


def read_solved(folder) -> KirigamiResult:
    """Read a solve output folder back (topology rebuilt from B.obj and the report's type)."""
    folder = Path(folder)
    try:
        report = json.loads((folder / "report.json").read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise DesignError(f"{folder}: not a solved folder (no report.json)") from None
    except json.JSONDecodeError as exc:
        raise DesignError(f"{folder / 'report.json'}: line {exc.lineno}: invalid JSON") from None

    def mesh(name):
        path = folder / name
        try:
            vertices, polygons, _ = parse_obj(path.read_text(encoding="utf-8"), str(path))
        except FileNotFoundError:
            raise DesignError(f"{path}: missing") from None
        return vertices, np.array(polygons, dtype=np.int64)

    B, base_faces = mesh("B.obj")
    Bbar, _ = mesh("Bbar.obj")
    M, faces = mesh("M.obj")
    Mbar, faces_bar = mesh("Mbar.obj")
    base = QuadMesh(B, base_faces, name=folder.name, source=str(folder / "B.obj"))
    params = report.get("parameters", {})
    topology = build_topology(base, report["type"], cb_parity=int(params.get("cb_parity", 0)),
                              pyramid=bool(params.get("pyramid", False)), hexagons=bool(params.get("hexagons", False)),
                              cut_origin=params.get("cut_origin"))
    if not (np.array_equal(topology.faces, faces) and np.array_equal(faces, faces_bar)):
        raise DesignError(f"{folder}: M.obj / Mbar.obj do not match the {report['type']} topology of B.obj")
    metrics = Metrics(**report["metrics"])
    return KirigamiResult(topology=topology, base=base, M=M, Mbar=Mbar[:, :2], B=B, Bbar=Bbar[:, :2],
                          metrics=metrics, converged=bool(report["converged"]), failed=tuple(report.get("failed", ())),
                          iterations=int(report["iterations"]), seconds=float(report["seconds"]), parameters=params,
                          history=tuple(report.get("history", ())))
