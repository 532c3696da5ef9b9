"""Issue 14: output sets are all-or-nothing, never overwrite an input, are checked before the
solve, are locked against a second writer, and follow the umask."""
from __future__ import annotations

import os
import stat

import pytest

from kirigami_fab.cli.main import main
from kirigami_fab.io.solved import write_solved
from kirigami_fab.testing import flat_box_kirigami
from kirigami_fab.tolerances import DEFAULT_TOLERANCES


def one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("kirigami-fab: error: "), err
    return lines[0]


def snapshot(folder):
    return {p.relative_to(folder).as_posix(): (p.read_bytes() if p.is_file() else None)
            for p in sorted(folder.rglob("*"))}


@pytest.fixture
def solved(tmp_path):
    folder = tmp_path / "solved"
    write_solved(flat_box_kirigami(3, 2, kind="B"), folder, preview=False)
    return folder


@pytest.fixture
def no_solver(monkeypatch):
    """The solver must not run: the output folder is refused first."""
    import kirigami_fab.pipeline as solve_module

    def refuse(*args, **kwargs):
        raise AssertionError("the solver ran before --out was checked")
    monkeypatch.setattr(solve_module, "solve", refuse)


def test_out_whose_report_json_is_a_folder_is_refused_untouched(tmp_path, capsys, no_solver):
    out = tmp_path / "out"
    (out / "report.json").mkdir(parents=True)
    before = snapshot(out)
    assert main(["solve", "--surface", "enneper:n=4", "--out", str(out), "--quiet"]) == 2
    one_error_line(capsys.readouterr().err)
    assert snapshot(out) == before


def test_base_out_that_is_a_folder_is_refused_before_the_work(tmp_path, capsys, monkeypatch):
    import kirigami_fab.basemesh.remesh as remesh

    monkeypatch.setattr(remesh, "generate_base_mesh", lambda *a, **k: pytest.fail("generated before the check"))
    (tmp_path / "X.obj").mkdir()
    stl = tmp_path / "t.obj"
    stl.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n")
    assert main(["base", str(stl), "--out", str(tmp_path / "X.obj")]) == 2
    assert "X.obj: is a folder" in one_error_line(capsys.readouterr().err)


def test_solve_refuses_an_out_that_holds_the_input(tmp_path, capsys, no_solver):
    folder = tmp_path / "dir"
    folder.mkdir()
    (folder / "B.obj").write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\nl 1 2\n")
    before = snapshot(folder)
    assert main(["solve", str(folder / "B.obj"), "--out", str(folder), "--quiet"]) == 2
    assert "would overwrite the input" in one_error_line(capsys.readouterr().err)
    assert snapshot(folder) == before


def test_export_refuses_to_replace_its_solved_folder(solved, capsys):
    before = snapshot(solved)
    assert main(["export", str(solved), "--out", str(solved), "--quiet"]) == 2
    assert "would overwrite the input" in one_error_line(capsys.readouterr().err)
    assert snapshot(solved) == before


@pytest.mark.parametrize("command", ["solve", "export"])
def test_empty_out_is_refused(tmp_path, capsys, monkeypatch, no_solver, command):
    monkeypatch.chdir(tmp_path)
    assert main([command, "--surface", "enneper:n=4", "--out", "", "--quiet"]) == 2
    assert "empty" in one_error_line(capsys.readouterr().err)
    assert list(tmp_path.iterdir()) == []


def test_unwritable_out_is_found_before_the_solve(tmp_path, capsys, no_solver):
    (tmp_path / "file.txt").write_text("x")
    assert main(["solve", "--surface", "enneper:n=4", "--out", str(tmp_path / "file.txt" / "o"), "--quiet"]) == 2
    assert "does not exist" in one_error_line(capsys.readouterr().err)


def test_non_empty_foreign_folder_is_not_replaced(tmp_path, capsys, solved):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("keep me")
    assert main(["export", str(solved), "--out", str(out), "--quiet", "--formats", "svg"]) == 2
    assert "did not write" in one_error_line(capsys.readouterr().err)
    assert snapshot(out) == {"thesis.tex": b"keep me"}


def test_files_the_user_added_to_an_output_folder_are_kept(tmp_path, solved):
    out = tmp_path / "e"
    assert main(["export", str(solved), "--out", str(out), "--quiet", "--formats", "svg,dxf", "--no-preview"]) == 0
    (out / "notes.txt").write_text("mine")
    assert main(["export", str(solved), "--out", str(out), "--quiet", "--formats", "svg", "--no-preview"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["manifest.json", "notes.txt", "report.html", "sheet-01.svg"]


def test_stale_staging_folders_are_removed(tmp_path, solved):
    out = tmp_path / "e"
    for name in (".e.staging-killed", ".e.export-killed"):   # ours and the earlier export's prefix
        (tmp_path / name).mkdir()
        (tmp_path / name / "sheet-01.dxf").write_text("half")
    assert main(["export", str(solved), "--out", str(out), "--quiet", "--formats", "svg", "--no-preview"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["e", "solved"]


def test_second_writer_is_refused_in_one_line(tmp_path, solved, capsys):
    from kirigami_fab.io.export import export_output

    out = tmp_path / "e"
    assert main(["export", str(solved), "--out", str(out), "--quiet", "--formats", "svg", "--no-preview"]) == 0
    before = snapshot(out)
    with export_output(out):            # a first writer holds the folder
        assert main(["export", str(solved), "--out", str(out), "--quiet", "--formats", "dxf"]) == 2
        assert "another kirigami-fab is writing" in one_error_line(capsys.readouterr().err)
    assert snapshot(out) == before
    assert main(["export", str(solved), "--out", str(out), "--quiet", "--formats", "dxf", "--no-preview"]) == 0


@pytest.mark.parametrize("umask,file_mode,dir_mode", [(0o022, 0o644, 0o755), (0o027, 0o640, 0o750)])
def test_permissions_follow_the_umask(tmp_path, solved, umask, file_mode, dir_mode):
    old = os.umask(umask)
    try:
        assert main(["export", str(solved), "--out", str(tmp_path / "e"), "--quiet", "--formats", "svg"]) == 0
        write_solved(flat_box_kirigami(2, 2, kind="B"), tmp_path / "s", preview=False)
        from kirigami_fab.io.obj import write_obj
        write_obj(tmp_path / "one.obj", [[0, 0, 0], [1, 0, 0], [1, 1, 0]], [[0, 1, 2]])
    finally:
        os.umask(old)
    for folder in (tmp_path / "e", tmp_path / "s"):
        assert stat.S_IMODE(folder.stat().st_mode) == dir_mode
        for p in folder.iterdir():
            assert stat.S_IMODE(p.stat().st_mode) == file_mode, p.name
    assert stat.S_IMODE((tmp_path / "one.obj").stat().st_mode) == file_mode


def test_a_failed_export_leaves_the_old_set(tmp_path, solved, monkeypatch, capsys):
    from kirigami_fab.io import registry

    out = tmp_path / "e"
    assert main(["export", str(solved), "--out", str(out), "--quiet", "--formats", "svg,lbrn2"]) == 0
    before = snapshot(out)

    def broken(sheet, *, reproducible=False):
        raise OSError(28, "No space left on device")
    monkeypatch.setitem(registry.WRITERS, "lbrn2", registry.Writer("lbrn2", "lbrn2", broken))
    assert main(["export", str(solved), "--out", str(out), "--quiet", "--formats", "dxf,lbrn2"]) == 2
    assert "No space left" in one_error_line(capsys.readouterr().err)
    assert snapshot(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["e", "solved"]


def test_non_convergence_still_exits_1_naming_the_tolerance_and_writes_the_set(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["solve", "--surface", "enneper:n=4", "--iterations", "0", "--out", str(out), "--quiet",
                 "--no-preview"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "did not converge (L-Err" in err[0] and f"> {DEFAULT_TOLERANCES.l_err:.0e}" in err[0]
    assert sorted(p.name for p in out.iterdir()) == ["B.obj", "Bbar.obj", "M.obj", "Mbar.obj", "report.html",
                                                     "report.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o"]
