"""The solve output folder: M.obj, Mbar.obj, B.obj, Bbar.obj, report.json (and preview.png)."""
from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from ..boundary import error_boundary
from ..errors import DesignError
from ..geometry.curvature import curvature_report
from ..kinds import build_topology, kind_names
from ..mesh.checks import check_quad_mesh
from ..mesh.quadmesh import QuadMesh
from ..preview import save_curvature_preview, save_preview
from ..result import KirigamiResult, Metrics
from .obj import format_obj, obj_text, parse_obj, read_input_file
from .output_set import OutputSet, SetKind
from .report_html import REPORT_HTML, write_report_html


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
        "timings": result.timings,
        "parameters": result.parameters,
        "history": [float(c) for c in result.history],
        **_kind_fields(result),
    }


def _kind_fields(result: KirigamiResult) -> dict:
    """Fields of the further kinds: the Gauss curvature read off the unfolding (C, support)."""
    curvature = curvature_report(result)
    return {} if curvature is None else {"gauss_curvature": curvature}


#: the files of a solve output folder (report.json marks the folder as one)
SOLVED_FILES = ("M.obj", "Mbar.obj", "B.obj", "Bbar.obj", "report.json", "preview.png", "curvature.png", "report.html")
SOLVED_SET = SetKind(marker="report.json", files=lambda folder: set(SOLVED_FILES))
#: keys a report.json may have (report_dict's, plus those of further kinds)
REPORT_KEYS = frozenset({"type", "converged", "failed", "iterations", "seconds", "metrics", "counts", "closing_pairs",
                         "base_vertex", "face_kind", "face_base", "timings", "parameters", "history", "gauss_curvature"})


def solved_output(out_dir, inputs=()) -> OutputSet:
    """The :class:`OutputSet` of a solve folder (open it before solving, see write_solved)."""
    return OutputSet(out_dir, SOLVED_SET, inputs=inputs)


def write_solved(result: KirigamiResult, out_dir, *, preview: bool = True, report: bool = True) -> list[Path]:
    """Write the solve outputs into ``out_dir`` all-or-nothing (a staged set swapped in whole).

    With ``report`` also report.html (:mod:`kirigami_fab.io.report_html`).

    ``out_dir`` is a folder path or an open :class:`OutputSet` (then the caller closes it).
    Returns the paths of the files in the output folder.
    """
    output = out_dir if isinstance(out_dir, OutputSet) else solved_output(out_dir)
    owned = not output.is_open
    output.open()
    try:
        names = _write_solved_files(result, output.path, preview=preview, report=report)
        output.commit()
    finally:
        if owned:
            output.close()
    return [output.out / name for name in names]


def _write_solved_files(result: KirigamiResult, stage: Path, *, preview: bool, report: bool) -> list[str]:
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
        (stage / name).write_text(text, encoding="utf-8", newline="\n")
        written.append(name)
    if preview:
        save_preview(result, stage / "preview.png")
        written.append("preview.png")
        if "gauss_curvature" in _kind_fields(result):
            save_curvature_preview(result, stage / "curvature.png")
            written.append("curvature.png")
    if report:
        write_report_html(stage / REPORT_HTML, result)
        written.append(REPORT_HTML)
    return written


def _report(folder: Path) -> dict:
    """report.json of a solved folder, checked: an object with a known type and known keys."""
    path = folder / "report.json"
    text = read_input_file(path, what="a report", text=True,
                           missing=f"{folder}: not a solved folder (no report.json)")
    try:
        report = json.loads(text)
    except json.JSONDecodeError as exc:
        raise DesignError(f"{path}: line {exc.lineno}: invalid JSON") from None
    if not isinstance(report, dict):
        raise DesignError(f"{path}: expected a JSON object, got {type(report).__name__}")
    unknown = sorted(set(report) - REPORT_KEYS)
    if unknown:
        raise DesignError(f"{path}: unknown key {unknown[0][:40]!r}")
    for key, kind in (("type", str), ("converged", bool), ("iterations", int), ("seconds", (int, float)),
                      ("metrics", dict)):
        if key not in report:
            raise DesignError(f"{path}: missing key {key!r}")
        if not isinstance(report[key], kind) or (kind is int and isinstance(report[key], bool)):
            raise DesignError(f"{path}: {key!r} has the wrong type ({type(report[key]).__name__})")
    if report["type"] not in kind_names():
        raise DesignError(f"{path}: unknown type {report['type'][:40]!r}; expected one of {', '.join(kind_names())}")
    for key, kind in (("parameters", dict), ("failed", list), ("history", list)):
        if not isinstance(report.get(key, kind()), kind):
            raise DesignError(f"{path}: {key!r} has the wrong type ({type(report[key]).__name__})")
    fields = {f.name for f in dataclasses.fields(Metrics)}
    bad = sorted(set(report["metrics"]) - fields) or \
        [k for k, v in report["metrics"].items() if isinstance(v, bool) or not isinstance(v, (int, float))]
    if bad:
        raise DesignError(f"{path}: metrics key {bad[0][:40]!r} is unknown or not a number")
    missing = sorted(f.name for f in dataclasses.fields(Metrics) if f.default is dataclasses.MISSING
                     and f.name not in report["metrics"])
    if missing:
        raise DesignError(f"{path}: metrics lack {missing[0]!r}")
    return report


def read_solved(folder) -> KirigamiResult:
    """Read a solve output folder back (topology rebuilt from B.obj and the report's type).

    Raises DesignError naming the file for anything that is not what write_solved writes.
    """
    folder = Path(folder)
    report = _report(folder)

    def mesh(name):
        path = folder / name
        vertices, polygons, _ = parse_obj(obj_text(path), str(path))
        if not polygons or len({len(p) for p in polygons}) != 1:
            raise DesignError(f"{path}: expected faces of one size")
        return vertices, np.array(polygons, dtype=np.int64)

    B, base_faces = mesh("B.obj")
    Bbar, bar_faces = mesh("Bbar.obj")
    M, faces = mesh("M.obj")
    Mbar, faces_bar = mesh("Mbar.obj")
    if not np.array_equal(base_faces, bar_faces) or len(B) != len(Bbar):
        raise DesignError(f"{folder}: Bbar.obj does not match B.obj")
    base = check_quad_mesh(QuadMesh(B, base_faces, name=folder.name, source=str(folder / "B.obj")))
    params = report.get("parameters", {})
    with error_boundary(f"{folder / 'report.json'}: parameters"):
        topology = build_topology(base, report["type"], cb_parity=int(params.get("cb_parity", 0)),
                                  pyramid=bool(params.get("pyramid", False)), hexagons=bool(params.get("hexagons", False)),
                                  cut_origin=params.get("cut_origin"))
    if not (np.array_equal(topology.faces, faces) and np.array_equal(faces, faces_bar)) or \
            len(M) != topology.n_vertices or len(Mbar) != len(M):
        raise DesignError(f"{folder}: M.obj / Mbar.obj do not match the {report['type']} topology of B.obj")
    metrics = Metrics(**report["metrics"])
    return KirigamiResult(topology=topology, base=base, M=M, Mbar=Mbar[:, :2], B=B, Bbar=Bbar[:, :2],
                          metrics=metrics, converged=bool(report["converged"]), failed=tuple(map(str, report.get("failed", ()))),
                          iterations=int(report["iterations"]), seconds=float(report["seconds"]), parameters=params,
                          history=tuple(float(c) for c in report.get("history", ()) if isinstance(c, (int, float))))
