"""Issue 14: every bad input ends in one line and exit 2 (or a clean solve), never a traceback or
a signal. Each test names the defect it pins; see also test_issue_014_output_sets.py."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import kirigami_fab
from kirigami_fab.cli.main import main
from kirigami_fab.io.obj import format_obj, parse_obj
from kirigami_fab.io.solved import write_solved
from kirigami_fab.mesh.samples import flat_grid
from kirigami_fab.testing import flat_box_kirigami

ROOT = Path(kirigami_fab.__file__).resolve().parents[1]

# quad meshes the OBJ reader accepts but the numerical stages used to crash on
QUAD = "v 0 0 0\nv 10 0 0\nv 10 10 0\nv 0 10 0\n"
DEGENERATE = {
    "unused_vertex": QUAD + "v 5 5 5\nf 1 2 3 4\n",
    "faces_meet_in_one_vertex": QUAD + "v 20 10 0\nv 20 20 0\nv 10 20 0\nf 1 2 3 4\nf 3 5 6 7\n",
    "two_corners_at_one_point": "v 0 0 0\nv 10 0 0\nv 10 10 0\nv 10 10 0\nf 1 2 3 4\n",
}


def run_cli(*args, cwd=None, timeout=240):
    """The real CLI in a subprocess: (returncode, stdout, stderr)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    done = subprocess.run([sys.executable, "-m", "kirigami_fab.cli.main", *map(str, args)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=timeout)
    return done.returncode, done.stdout, done.stderr


def one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("kirigami-fab: error: ") and "Traceback" not in err
    return lines[0]


def grid_obj(path: Path, scale: float = 1.0, n: int = 2) -> Path:
    mesh = flat_grid(n, n)
    vertices = np.asarray(mesh.vertices, dtype=float).copy()
    vertices[:, 2] += 0.05 * np.sin(vertices[:, 0]) * np.cos(vertices[:, 1])     # not flat: boxes have work
    path.write_text(format_obj(vertices * scale, mesh.faces))
    return path


# ---- crashes and tracebacks on input the readers accept -------------------------------------------
@pytest.mark.parametrize("command", [["solve"], ["solve", "--backend", "superlu"], ["export"]])
def test_unused_vertex_is_refused_not_a_sigfpe(tmp_path, command):
    path = tmp_path / "m.obj"
    path.write_text(DEGENERATE["unused_vertex"])
    code, _, err = run_cli(command[0], path, *command[1:], "--out", tmp_path / "out", "--quiet")
    assert code == 2 and code != -signal.SIGFPE
    assert "vertex 4 is not used by any face" in one_error_line(err)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("name,needle", [("faces_meet_in_one_vertex", "vertex 2 is non-manifold"),
                                         ("two_corners_at_one_point", "face 0 (line 5): corners 2 and 3")])
def test_degenerate_quads_are_refused_naming_the_place(tmp_path, capsys, name, needle):
    path = tmp_path / "m.obj"
    path.write_text(DEGENERATE[name])
    assert main(["solve", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    assert needle in one_error_line(capsys.readouterr().err)


@pytest.mark.parametrize("command", ["solve", "base"])
def test_single_triangle_is_refused(tmp_path, capsys, command):
    path = tmp_path / "t.obj"
    path.write_text("v 0 0 0\nv 10 0 0\nv 0 10 0\nf 1 2 3\n")
    out = tmp_path / ("out.obj" if command == "base" else "out")
    assert main([command, str(path), "--out", str(out), "--quiet"] if command == "solve"
                else [command, str(path), "--out", str(out)]) == 2
    assert "at least 2 triangles" in one_error_line(capsys.readouterr().err)
    assert not out.exists()


def test_grid_at_1e100_is_refused_naming_the_range_and_1e70_solves_without_overflow(tmp_path):
    code, out, err = run_cli("solve", grid_obj(tmp_path / "g100.obj", 1e100), "--out", tmp_path / "o100", "--quiet")
    assert code == 2 and "beyond the computable range (|x| <= 1e+75)" in one_error_line(err)
    code, out, err = run_cli("solve", grid_obj(tmp_path / "g70.obj", 1e70), "--out", tmp_path / "o70", "--quiet",
                             "--no-preview")
    assert code == 0 and "converged" in out
    assert "overflow" not in err and "Traceback" not in err


def test_1e160_square_is_one_clear_line_without_warnings(tmp_path, capsys):
    path = tmp_path / "s.obj"
    path.write_text("v 0 0 0\nv 1e160 0 0\nv 1e160 1e160 0\nv 0 1e160 0\nf 1 2 3 4\n")
    assert main(["solve", str(path), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert "vertex 1" in line and "1e+160" in line and "--units" in line


def test_solving_at_1e10_mm_behaves_like_1_mm(tmp_path):
    results, extents = {}, {}
    for scale in (1.0, 1e10):
        code, out, _ = run_cli("solve", grid_obj(tmp_path / f"g{scale:g}.obj", scale, n=3), "--out",
                               tmp_path / f"o{scale:g}", "--quiet", "--no-preview")
        report = json.loads((tmp_path / f"o{scale:g}" / "report.json").read_text())
        results[scale] = (code, report["converged"], report["metrics"]["l_err"])
        M = parse_obj((tmp_path / f"o{scale:g}" / "M.obj").read_text())[0]
        extents[scale] = np.ptp(M, axis=0).max()
    assert extents[1e10] / extents[1.0] == pytest.approx(1e10, rel=1e-6)     # the result at the design's size
    assert results[1.0][:2] == results[1e10][:2] == (0, True)
    assert results[1e10][2] == pytest.approx(results[1.0][2], rel=1e-3, abs=1e-12)


@pytest.mark.parametrize("option", ["n=nan", "n=inf", "size=inf", "size=1e308", "size=1e-300", "n=4,n=5", "n=1_0"])
def test_surface_options_out_of_range_are_one_line(tmp_path, capsys, option):
    assert main(["solve", "--surface", f"enneper:{option}", "--out", str(tmp_path / "o"), "--quiet"]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert "surface option" in line and not (tmp_path / "o").exists()


@pytest.mark.parametrize("argv,needle", [
    (["solve", "--surface", "enneper:n=4", "--wplanarity", "-1"], "--wplanarity"),
    (["solve", "--surface", "enneper:n=4", "--wplanarity", "nan"], "--wplanarity"),
    (["solve", "--surface", "enneper:n=4", "--wfair", "inf"], "--wfair"),
    (["solve", "--surface", "enneper:n=4", "--sf", "1.5"], "--sf"),
    (["base", "m.stl", "--max-distortion", "-1"], "--max-distortion"),
    (["solve", "--bogus"], "unrecognized arguments"),
])
def test_bad_options_are_refused_in_one_line_without_usage(tmp_path, capsys, argv, needle):
    out = ["--out", str(tmp_path / ("o.obj" if argv[0] == "base" else "o"))]
    assert main(argv + out) == 2
    line = one_error_line(capsys.readouterr().err)
    assert needle in line and "usage:" not in line


# ---- solved folders read back ----------------------------------------------------------------------
def _solved(tmp_path) -> Path:
    folder = tmp_path / "solved"
    write_solved(flat_box_kirigami(2, 2, kind="B"), folder, preview=False)
    return folder


@pytest.mark.parametrize("edit,needle", [
    (lambda r: [], "expected a JSON object"),
    (lambda r: {k: v for k, v in r.items() if k != "type"}, "missing key 'type'"),
    (lambda r: {**r, "colour": 1}, "unknown key 'colour'"),
    (lambda r: {**r, "type": "Z"}, "unknown type 'Z'"),
    (lambda r: {**r, "metrics": {**r["metrics"], "l_err": "x"}}, "metrics key 'l_err'"),
])
def test_bad_report_json_is_one_line(tmp_path, capsys, edit, needle):
    folder = _solved(tmp_path)
    report = json.loads((folder / "report.json").read_text())
    (folder / "report.json").write_text(json.dumps(edit(report)))
    assert main(["export", str(folder), "--out", str(tmp_path / "e"), "--quiet"]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert "report.json" in line and needle in line and not (tmp_path / "e").exists()


def test_m_obj_not_utf8_is_one_line(tmp_path, capsys):
    folder = _solved(tmp_path)
    (folder / "M.obj").write_bytes(b"v 0 0 0\n\xff\xfe\n")
    assert main(["export", str(folder), "--out", str(tmp_path / "e"), "--quiet"]) == 2
    assert "M.obj: not a text OBJ file" in one_error_line(capsys.readouterr().err)


def test_export_sf_0_force_names_the_cause_not_geos(tmp_path, capsys):
    assert main(["export", "--surface", "enneper:n=4", "--sf", "0", "--force", "--out", str(tmp_path / "e"),
                 "--quiet", "--no-preview"]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert "sf = 0" in line and "GEOS" not in line and not (tmp_path / "e").exists()


# ---- the small things -------------------------------------------------------------------------------
def test_utf8_bom_is_accepted(tmp_path):
    path = tmp_path / "bom.obj"
    path.write_bytes(b"\xef\xbb\xbf" + grid_obj(tmp_path / "g.obj").read_bytes())
    from kirigami_fab.io.obj import read_quad_obj
    assert read_quad_obj(path).n_faces == 4


@pytest.mark.parametrize("separator", ["\x0c", "\u2028", "\x85", "\x1c", "\x0b"])
def test_line_numbers_count_newlines_only(tmp_path, capsys, separator):
    path = tmp_path / "m.obj"
    path.write_text(f"# a{separator}comment\n" + QUAD + "f 1 2 3 9\n", encoding="utf-8")
    assert main(["solve", str(path), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    assert "line 6: face index 9 out of range" in one_error_line(capsys.readouterr().err)


def test_huge_index_gives_a_short_line(tmp_path, capsys):
    path = tmp_path / "m.obj"
    path.write_text(QUAD + "f 1 2 3 " + "9" * 100_000 + "\n")
    assert main(["solve", str(path), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert len(line) < 300 and "line 5" in line


@pytest.mark.parametrize("token", ["+1", "1_0", "0x1", "１"])
def test_face_indices_are_plain_integers(tmp_path, capsys, token):
    path = tmp_path / "m.obj"
    path.write_text(QUAD * 3 + f"f {token} 2 3 4\n", encoding="utf-8")
    assert main(["solve", str(path), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    assert "line 13: cannot parse face index" in one_error_line(capsys.readouterr().err)


def test_bad_cut_prints_no_info_line_first(tmp_path, capsys):
    path = grid_obj(tmp_path / "g.obj", n=3)
    path.write_text(path.read_text() + "l 1 2 3\n")
    assert main(["solve", str(path), "--cut", "0,999", "--out", str(tmp_path / "o")]) == 2    # not --quiet
    one_error_line(capsys.readouterr().err)


def test_export_of_an_obj_honours_its_cut_polylines(tmp_path, monkeypatch):
    calls = []

    def fake_solve(design, kind="B", options=None, **kwargs):
        calls.append(options)
        return flat_box_kirigami(3, 3, kind=kind)
    monkeypatch.setattr(kirigami_fab, "solve", fake_solve, raising=False)
    path = grid_obj(tmp_path / "g.obj", n=3)
    path.write_text(path.read_text() + "l 1 2 3\n")
    assert main(["export", str(path), "--out", str(tmp_path / "e"), "--quiet", "--no-preview", "--formats", "svg"]) == 0
    assert [list(c) for c in calls[0].cuts] == [[0, 1, 2]]


def test_export_of_an_stl_reads_it_as_a_mesh(tmp_path, capsys):
    path = tmp_path / "one.stl"
    path.write_text("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\n"
                    "endfacet\nendsolid x\n")
    assert main(["export", str(path), "--out", str(tmp_path / "e"), "--quiet"]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert "OBJ statement" not in line and "one.stl: 1 face(s)" in line


def test_bed_too_small_blames_the_option_not_the_material(tmp_path, capsys):
    assert main(["export", "--out", str(tmp_path / "e"), "--bed", "10x10", "--quiet"]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert "--bed 10x10" in line and ".toml" not in line


def test_warnings_of_a_failed_run_are_not_printed(tmp_path, capsys):
    path = tmp_path / "m.obj"
    path.write_text(DEGENERATE["two_corners_at_one_point"])
    assert main(["solve", str(path), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    assert "kirigami-fab: warning" not in capsys.readouterr().err
