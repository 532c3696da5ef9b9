"""report.html without a browser: embedded numbers, the fold path it carries, faults, sheets, CLI."""
from __future__ import annotations

import json
import re

import numpy as np
import pytest

from kirigami_fab.cli.main import main
from kirigami_fab.fold_path import FoldPath, rotation_exp
from kirigami_fab.io.report_html import (REPORT_KEYS, assembly_guide, decode_array, read_report_data,
                                         render_report_html)
from kirigami_fab.io.solved import read_solved, write_solved
from kirigami_fab.testing import flat_box_kirigami
from report_helpers import faulty_kirigami

# namespace names, never fetched
ALLOWED_URLS = {"http://www.w3.org/2000/svg", "http://www.w3.org/1999/xhtml", "http://www.w3.org/1999/xlink"}


@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    """A real solve of a small curved design written by write_solved (report.json and report.html)."""
    from kirigami_fab.mesh.surfaces import parse_surface
    from kirigami_fab import solve

    folder = tmp_path_factory.mktemp("solved")
    result = solve(parse_surface("enneper:n=6"), "B")
    write_solved(result, folder, preview=False)
    return result, folder


def page_fold_vertices(data: dict, t: float) -> np.ndarray:
    """The page script's fold evaluation (report_app.js, foldVertices) restated in numpy."""
    mesh, fold = data["mesh"], data["fold"]
    flat = np.column_stack([decode_array(mesh["flat"], "f8", 2), np.zeros(mesh["n_vertices"])])
    folded = decode_array(mesh["folded"], "f8", 3)
    faces = decode_array(mesh["faces"], "u4", 4).astype(np.int64)
    parent = decode_array(fold["parent"], "i4")
    order = decode_array(fold["order"], "u4")
    rotvec, centre, advance = (decode_array(fold[k], "f8", 3) for k in ("rotvec", "centre", "advance"))

    def mean(s):
        S = rotation_exp(s * rotvec)
        sd = centre - np.einsum("fij,fj->fi", S, centre) + s * advance
        R, D = np.zeros_like(S), np.zeros_like(sd)
        for f in order:                       # root first, as the page does
            p = parent[f]
            R[f], D[f] = (S[f], sd[f]) if p < 0 else (R[p] @ S[f], R[p] @ sd[f] + D[p])
        corners = np.einsum("fij,fkj->fki", R, flat[faces]) + D[:, None, :]
        count = np.bincount(faces.ravel(), minlength=len(flat))
        out = np.stack([np.bincount(faces.ravel(), corners[..., k].ravel(), len(flat)) for k in range(3)], 1)
        return out / count[:, None]

    return mean(t) + t * (folded - mean(1.0))


def test_embedded_metrics_equal_report_json(solved):
    result, folder = solved
    page = (folder / "report.html").read_text(encoding="utf-8")
    report = json.loads((folder / "report.json").read_text(encoding="utf-8"))
    data = read_report_data(page)
    assert data["report"] == {k: report[k] for k in REPORT_KEYS}
    assert set(data["report"]["metrics"]) == set(result.metrics.as_dict())


def test_embedded_meshes_are_M_and_Mbar_exactly(solved):
    result, folder = solved
    data = read_report_data((folder / "report.html").read_text(encoding="utf-8"))
    np.testing.assert_array_equal(decode_array(data["mesh"]["folded"], "f8", 3), result.M)
    np.testing.assert_array_equal(decode_array(data["mesh"]["flat"], "f8", 2), result.Mbar)
    np.testing.assert_array_equal(decode_array(data["mesh"]["faces"], "u4", 4), result.faces)
    back = read_solved(folder)                          # and the OBJ files to their printed precision
    np.testing.assert_allclose(decode_array(data["mesh"]["folded"], "f8", 3), back.M, atol=1e-5)


def test_fold_slider_ends_are_Mbar_and_M_and_follows_the_fold_path(solved):
    result, folder = solved
    data = read_report_data((folder / "report.html").read_text(encoding="utf-8"))
    size = float(np.ptp(result.M, axis=0).max())
    np.testing.assert_allclose(page_fold_vertices(data, 0.0), result.Mbar3, rtol=0, atol=1e-12 * size)
    np.testing.assert_allclose(page_fold_vertices(data, 1.0), result.M, rtol=0, atol=1e-12 * size)
    path = FoldPath.from_result(result)
    for t in (0.25, 0.5, 0.8):
        np.testing.assert_allclose(page_fold_vertices(data, t), path.vertices(t), rtol=0, atol=1e-9 * size)
    halfway = page_fold_vertices(data, 0.5)
    assert np.abs(halfway - result.M).max() > 0.01 * size and np.abs(halfway - result.Mbar3).max() > 0.01 * size


def test_fields_faults_and_folds_are_per_face(solved):
    result, folder = solved
    data = read_report_data((folder / "report.html").read_text(encoding="utf-8"))
    n = result.topology.n_faces
    planarity = decode_array(data["fields"]["planarity"]["values"], "f4")
    assert len(planarity) == n
    np.testing.assert_allclose(planarity.max(), result.metrics.planarity_max, rtol=1e-6)
    angle = decode_array(data["fields"]["fold_angle"]["values"], "f4")
    assert 0 < angle.max() <= 180
    mountain = decode_array(data["edges"]["mountain"], "u4", 2)
    valley = decode_array(data["edges"]["valley"], "u4", 2)
    angles = dict(zip(map(tuple, result.topology.edges), result.fold_angles, strict=True))
    assert len(mountain) and len(valley)
    assert all(angles[tuple(e)] > 0 for e in mountain) and all(angles[tuple(e)] < 0 for e in valley)
    assert all(not f["faces"] for f in data["faults"].values())      # a converged design has none


def test_faulty_faces_are_listed_and_marked_on_the_sheet():
    from kirigami_fab.cli.report import sheets_for
    from kirigami_fab.fabrication import load_material

    result, face = faulty_kirigami()
    assert result.metrics.flipped_faces >= 1 and not result.converged
    layout, manifest = sheets_for(result, load_material("paper300gsm"))
    page = render_report_html(result, layout=layout, manifest=manifest)
    data = read_report_data(page)
    assert face in data["faults"]["flipped"]["faces"]
    assert data["report"]["failed"] and not data["report"]["converged"]
    assert 'data-layer="FAULTS"' in page


def test_a_metric_that_is_not_finite_is_written_as_null():
    # a non-finite metric (a collision depth of inf, once) made the page refuse to be written
    from dataclasses import replace

    result, _ = faulty_kirigami()
    broken = replace(result, metrics=replace(result.metrics, collision_depth_max=float("inf")))
    data = read_report_data(render_report_html(broken))
    assert data["report"]["metrics"]["collision_depth_max"] is None


def test_page_is_compact(solved):
    """Meshes are stored as binary: beyond three.js (~1 MB) a few hundred bytes per vertex of M."""
    result, folder = solved
    size = (folder / "report.html").stat().st_size
    assert size < 1.1e6 + 300 * result.topology.n_vertices, size


def test_page_loads_nothing(solved):
    _, folder = solved
    page = (folder / "report.html").read_text(encoding="utf-8")
    assert "default-src 'none'" in page                                   # the browser refuses any fetch
    assert set(re.findall(r"https?://[^\s\"'<>)\\]+", page)) <= ALLOWED_URLS
    assert not re.search(r"""<(script|link|img|iframe)[^>]*\b(src|href)\s*=\s*["']?(?!data:)""", page)


def test_assembly_guide_folds_every_box_once_ring_by_ring():
    result = flat_box_kirigami(4, 3)
    guide = assembly_guide(result, FoldPath.from_result(result))
    listed = [int(b) for s in guide["steps"] for b in re.findall(r"\d+", s["text"].split(":")[0])]
    assert sorted(listed) == list(range(1, len(result.topology.box_faces) + 1))
    step = guide["step_of_face"]
    # a box's faces are in one step, and neighbouring boxes are at most one ring apart
    assert all(len(set(step[result.topology.face_base == b])) == 1 for b in range(result.topology.n_base_faces))
    assert step.max() == len(guide["steps"]) - 1 and "engraved side up" in guide["side_up"]


def test_cli_report_of_a_solved_and_exported_folder(tmp_path, capsys):
    solved_dir, export_dir = tmp_path / "solved", tmp_path / "sheets"
    write_solved(flat_box_kirigami(6, 5), solved_dir, preview=False, report=False)
    assert main(["export", str(solved_dir), "--material", "paper300gsm", "--bed", "200x150", "--out", str(export_dir),
                 "--formats", "svg", "--no-preview", "--reproducible"]) == 0
    exported = (export_dir / "report.html").read_text(encoding="utf-8")
    manifest = json.loads((export_dir / "manifest.json").read_text())
    assert "report.html" in manifest["files"]
    assert main(["report", str(solved_dir), "--sheets", str(export_dir)]) == 0
    again = read_report_data((solved_dir / "report.html").read_text(encoding="utf-8"))
    sheets = again["sheets"]
    assert sheets == read_report_data(exported)["sheets"]
    assert len(sheets["sheets"]) == len(manifest["sheets"]) >= 2 and sheets["estimated_job_seconds"] > 0
    assert sheets["material"]["kerf_mm"] == manifest["material"]["kerf_mm"]
    assert {p["name"] for p in sheets["bill"]} == {p["name"] for p in manifest["parts"]}
    assert again["assembly"]["joints"] and all(j["label"].startswith("J") for j in again["assembly"]["joints"])
    # the sheets are at true proportions: one <svg> per sheet with the bed's viewBox in mm
    w, h = manifest["material"]["bed_mm"]
    assert exported.count(f'viewBox="0 0 {w:g} {h:g}"') == len(manifest["sheets"])
    # every folding step can be shown on the sheets
    steps = set(decode_array(again["assembly"]["step_of_face"], "u2").tolist())
    assert {int(k) for k in re.findall(r'<path class="step" data-step="(\d+)"', exported)} == steps


def test_cli_report_refuses_another_designs_sheets(tmp_path, capsys):
    a, b, sheets = tmp_path / "a", tmp_path / "b", tmp_path / "sheets"
    write_solved(flat_box_kirigami(2, 2), a, preview=False, report=False)
    write_solved(flat_box_kirigami(4, 3), b, preview=False, report=False)
    assert main(["export", str(a), "--material", "paper300gsm", "--out", str(sheets), "--formats", "svg",
                 "--no-preview"]) == 0
    capsys.readouterr()
    assert main(["report", str(b), "--sheets", str(sheets)]) == 2
    err = capsys.readouterr().err
    assert "were not made from this solved folder" in err and err.count("\n") == 1
    assert not (b / "report.html").exists()
    assert main(["report", str(tmp_path / "nowhere")]) == 2
    assert "not a solved folder" in capsys.readouterr().err
