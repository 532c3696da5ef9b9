"""``kirigami-fab export`` end to end: files, manifest, errors, all-or-nothing output."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

import kirigami_fab
from kirigami_fab.cli.main import main
from kirigami_fab.errors import ExportError
from kirigami_fab.io.export import export_sheets
from kirigami_fab.testing import flat_box_kirigami


@pytest.fixture
def fake_solve(monkeypatch):
    """Replace the solver by the exact flat-grid kirigami (the CLI path, not the solver, is tested here)."""
    calls = []

    def solve(design, kind="B", options=None, *, progress=None):
        calls.append((design, kind, options))
        return flat_box_kirigami(3, 2, kind=kind)
    monkeypatch.setattr(kirigami_fab, "solve", solve, raising=False)
    return calls


def test_export_default_design_writes_every_file(tmp_path, fake_solve, capsys):
    out = tmp_path / "out"
    assert main(["export", "--material", "paper300gsm", "--out", str(out), "--reproducible"]) == 0
    from kirigami_fab.mesh.surfaces import DEFAULT_SURFACE
    assert fake_solve and fake_solve[0][0].name.startswith(DEFAULT_SURFACE.split(":")[0])
    names = sorted(p.name for p in out.iterdir())
    assert names == ["manifest.json", "report.html", "sheet-01.dxf", "sheet-01.gcode", "sheet-01.lbrn2", "sheet-01.svg",
                     "sheets.png"]
    m = json.loads((out / "manifest.json").read_text())
    assert m["material"]["name"] == "paper300gsm" and m["files"] == names
    assert m["total_cut_length_mm"] > m["through_cut_length_mm"] > 0 and m["estimated_job_seconds"] > 0
    assert len(m["sheets"]) == 1 and m["sheets"][0]["parts"] == ["P01"]
    faces = {v["face"] for v in m["labels"].values() if v["kind"] in ("top", "side", "flat")}
    assert len(faces) >= 0.9 * m["design"]["faces"]
    assert "1 sheet(s)" in capsys.readouterr().out


def test_export_reproducible_is_byte_identical(tmp_path, fake_solve):
    for name in ("a", "b"):
        assert main(["export", "--surface", "enneper", "--material", "plywood1.5", "--out", str(tmp_path / name),
                     "--reproducible", "--formats", "dxf,svg,lbrn2,gcode,dxf-r12"]) == 0
    for p in (tmp_path / "a").iterdir():
        if p.suffix != ".png":
            assert p.read_bytes() == (tmp_path / "b" / p.name).read_bytes(), p.name


def test_split_across_sheets_and_stale_files_removed(tmp_path, fake_solve):
    out = tmp_path / "out"
    assert main(["export", "--material", "paper300gsm", "--out", str(out), "--bed", "75x60", "--formats", "svg"]) == 0
    m = json.loads((out / "manifest.json").read_text())
    assert len(m["sheets"]) >= 2 and len(m["parts"]) >= 2
    assert any(v["kind"] == "joint" for v in m["labels"].values())
    assert main(["export", "--material", "paper300gsm", "--out", str(out), "--formats", "svg"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["manifest.json", "report.html", "sheet-01.svg", "sheets.png"]


def test_solved_folder_source(tmp_path):
    from kirigami_fab.io.solved import write_solved
    write_solved(flat_box_kirigami(2, 2, kind="CB"), tmp_path / "solved", preview=False)
    assert main(["export", str(tmp_path / "solved"), "--material", "cardboard1", "--out", str(tmp_path / "o"),
                 "--formats", "dxf", "--no-preview"]) == 0
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == ["manifest.json", "report.html", "sheet-01.dxf"]


@pytest.mark.parametrize("args,needle", [
    (["--material", "balsa"], "unknown material 'balsa'"),
    (["--formats", "dxf,pdf"], "unknown format 'pdf'"),
    (["--bed", "big"], "--bed"),
    (["--out", "{tmp}/file.txt/out"], "does not exist"),
    (["--out", "{tmp}/file.txt"], "not a folder"),
    (["{tmp}/missing.obj"], "no such file"),
])
def test_errors_are_one_line_and_write_nothing(tmp_path, fake_solve, capsys, args, needle):
    (tmp_path / "file.txt").write_text("x")
    before = sorted(p.name for p in tmp_path.iterdir())
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    if "--out" not in args:
        args += ["--out", str(tmp_path / "out")]
    assert main(["export", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and len(err.splitlines()) == 1 and err.startswith("kirigami-fab: error:")
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_bad_preset_file_names_the_key(tmp_path, fake_solve, capsys):
    from kirigami_fab.fabrication import load_material
    text = Path(load_material("plywood1.5").source).read_text().replace("kerf = 0.15", "kerf = -1")
    (tmp_path / "mine.toml").write_text(text)
    assert main(["export", "--material", str(tmp_path / "mine.toml"), "--out", str(tmp_path / "out")]) == 2
    assert "material.kerf" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_failure_mid_export_leaves_nothing(tmp_path, monkeypatch):
    from kirigami_fab.io import registry

    def broken(sheet, *, reproducible=False):
        raise OSError(28, "No space left on device")
    monkeypatch.setitem(registry.WRITERS, "gcode", registry.Writer("gcode", "gcode", broken))
    r = flat_box_kirigami(2, 2)
    with pytest.raises(ExportError, match="No space left"):
        export_sheets(r, "paper300gsm", tmp_path / "new")
    assert list(tmp_path.iterdir()) == []                       # no output folder, no staging left
    (tmp_path / "old").mkdir()
    (tmp_path / "old" / "keep.txt").write_text("mine")
    with pytest.raises(ExportError):
        export_sheets(r, "paper300gsm", tmp_path / "old")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old"]
    assert sorted(p.name for p in (tmp_path / "old").iterdir()) == ["keep.txt"]


def test_step_export_through_the_cli(tmp_path):
    """--formats step writes folded.step and flat.step next to the sheets and records them in the manifest."""
    out = tmp_path / "o"
    assert main(["export", "--surface", "ellipsoid:n=4", "--material", "plywood1.5", "--out", str(out),
                 "--formats", "svg,step", "--quiet", "--reproducible"]) == 0
    m = json.loads((out / "manifest.json").read_text())
    assert {"folded.step", "flat.step"} <= set(m["files"])
    assert set(m["step"]["files"].values()) == {"folded.step", "flat.step"}
    for name in ("folded.step", "flat.step"):
        text = (out / name).read_text()
        assert text.startswith("ISO-10303-21;") and text.rstrip().endswith("END-ISO-10303-21;")


def test_real_solver_default_export(tmp_path):
    """The README's first command: the built-in design, solved with defaults, exported for plywood."""
    out = tmp_path / "out"
    assert main(["export", "--material", "plywood1.5", "--out", str(out), "--quiet"]) == 0
    m = json.loads((out / "manifest.json").read_text())
    assert m["design"]["converged"] and m["sheets"]
    import ezdxf
    for s in m["sheets"]:
        doc = ezdxf.readfile(out / s["files"][0])
        assert len(doc.audit().errors) == 0


def test_export_type_takes_every_kind_of_the_registry_by_name_or_alias(monkeypatch, capsys):
    from kirigami_fab.cli.main import build_parser
    from kirigami_fab.kinds import all_kinds

    parser = build_parser()
    for spec in all_kinds():
        for name in (spec.name, spec.name.lower(), *spec.aliases):
            assert parser.parse_args(["export", "--type", name]).kind == spec.name
    monkeypatch.setenv("COLUMNS", "2000")                 # one line per option: no words broken
    with pytest.raises(SystemExit):
        parser.parse_args(["export", "--help"])
    help_text = capsys.readouterr().out
    assert all(f"{spec.name}: {spec.description}" in help_text for spec in all_kinds())


@pytest.mark.parametrize("kind", ["c", "support"])
def test_export_solves_and_cuts_a_kind_other_than_B_and_CB(tmp_path, kind):
    """The sheets are those of the kind asked for: its topology's faces, converged, every face labelled."""
    from kirigami_fab import build_topology, parse_surface
    from kirigami_fab.kinds import get_kind

    out = tmp_path / kind
    assert main(["export", "--surface", "ellipsoid:n=4", "--type", kind, "--material", "paper300gsm", "--out", str(out),
                 "--formats", "svg", "--no-preview", "--no-report", "--quiet", "--reproducible"]) == 0
    m = json.loads((out / "manifest.json").read_text())
    topology = build_topology(parse_surface("ellipsoid:n=4").base_mesh(), kind)
    assert m["design"]["type"] == get_kind(kind).name and m["design"]["converged"]
    assert m["design"]["faces"] == topology.n_faces
    assert sorted(m["files"]) == ["manifest.json", "sheet-01.svg"]
    assert sorted(f for part in m["parts"] for f in part["faces"]) == list(range(topology.n_faces))


def test_export_unknown_type_is_one_line_exit_2_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["export", "--type", "hexagonal", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("kirigami-fab: error:") and len(err.splitlines()) == 1
    assert "unknown type 'hexagonal'" in err and "support" in err
    assert not out.exists()
