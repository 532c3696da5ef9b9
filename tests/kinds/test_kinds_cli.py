"""``kirigami-fab solve --type ...`` for every kind: same outputs as B / CB, clean refusals."""
import json

import numpy as np
import pytest

from kirigami_fab.cli.main import main



@pytest.mark.parametrize("kind,extra", [("C", []), ("support", []), ("gsupport", []),
                                        ("double", ["--hexagons"]), ("pyramid", []), ("CB", ["--pyramid"])])
def test_every_kind_from_the_cli(tmp_path, capsys, kind, extra):
    out = tmp_path / kind
    surface = "ellipsoid:n=4" if kind != "double" else "torus:n=4"
    code = main(["solve", "--surface", surface, "--type", kind.lower(), "--out", str(out), "--quiet",
                 "--no-preview", *extra])
    assert code == 0, capsys.readouterr()
    assert sorted(p.name for p in out.iterdir()) == ["B.obj", "Bbar.obj", "M.obj", "Mbar.obj", "report.html",
                                                           "report.json"]
    report = json.loads((out / "report.json").read_text())
    assert report["type"] == kind and report["converged"]
    assert report["metrics"]["colliding_pairs"] == 0
    assert report["parameters"]["pyramid"] == (kind in ("pyramid", "CB"))
    assert len(report["base_vertex"]) == report["counts"]["vertices"]


def test_cut_and_sf_file_from_the_cli(tmp_path, capsys):
    sf = tmp_path / "sf.txt"
    sf.write_text("\n".join(["0.4", "0.6"] * 8))
    code = main(["solve", "--surface", "torus:n=4", "--type", "B", "--cut", "2,7,12", "--sf", str(sf),
                 "--proximity", "surface", "--out", str(tmp_path / "o"), "--quiet", "--no-preview"])
    report = json.loads((tmp_path / "o" / "report.json").read_text())
    assert report["parameters"]["cuts"] == [[2, 7, 12]] and report["parameters"]["proximity"] == "surface"
    assert report["parameters"]["sf"] == [0.4, 0.6] * 8
    assert report["counts"]["base_vertices"] == 27
    assert code in (0, 1), capsys.readouterr()


@pytest.mark.parametrize("args,message", [
    (["--type", "hexagonal"], "unknown type"),
    (["--type", "C", "--pyramid"], "pyramid"),
    (["--cut", "0,12"], "not joined"),
    (["--sf", "missing.txt"], "not found"),
])
def test_bad_kind_options_exit_2_and_write_nothing(tmp_path, capsys, args, message):
    out = tmp_path / "never"
    argv = ["solve", "--surface", "ellipsoid:n=4", "--out", str(out), "--quiet", *args]
    assert main(argv) == 2                         # argparse refusals too: one line, exit 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and not out.exists()


@pytest.mark.parametrize("flag", [[], ["--no-umbilic-cuts"]])
def test_c_at_a_star_umbilic_from_the_cli_is_cut_into_sheets_and_reads_back(tmp_path, capsys, flag):
    from kirigami_fab.mesh.samples import principal_star_mesh
    from kirigami_fab.io.obj import write_obj
    from kirigami_fab.io.solved import read_solved
    from kirigami_fab.topology.boxes import checkerboard_boxes

    star = principal_star_mesh(3)
    design = tmp_path / "star.obj"
    write_obj(design, star.vertices, star.faces)
    out = tmp_path / "c"
    code = main(["solve", str(design), "--type", "C", "--out", str(out), "--quiet", "--no-preview", *flag])
    err = capsys.readouterr().err
    report = json.loads((out / "report.json").read_text())
    if flag:
        assert code == 1 and not report["converged"] and "umbilic_cuts" not in report["parameters"]
        assert "one sheet" not in err
        return
    assert code == 0 and report["converged"], err
    # one clean line for the user, not Python's warning with its source line
    (line,) = [x for x in err.splitlines() if "one sheet" in x]
    assert line.startswith("kirigami-fab: warning: ") and "vertex 0" in line and "warnings.warn" not in err
    assert len(report["parameters"]["umbilic_cuts"]) == 3
    # read back: the cut topology is rebuilt from the report, boxes coloured as on the uncut star
    back = read_solved(out)
    # each line splits its 3 vertices past the centre in two, the centre falls into 3 copies
    assert back.topology.kind == "C" and back.base.n_vertices == star.n_vertices + 3 * 3 + 2
    assert np.array_equal(back.topology.box_faces, np.flatnonzero(checkerboard_boxes(star)))
