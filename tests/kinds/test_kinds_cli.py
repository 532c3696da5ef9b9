"""``kirigami-fab solve --type ...`` for every kind: same outputs as B / CB, clean refusals."""
import json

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
    assert sorted(p.name for p in out.iterdir()) == ["B.obj", "Bbar.obj", "M.obj", "Mbar.obj", "report.json"]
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
    if args[1] == "hexagonal":                     # argparse refuses the value itself (exit 2)
        with pytest.raises(SystemExit) as stop:
            main(argv)
        assert stop.value.code == 2
    else:
        assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and not out.exists()
