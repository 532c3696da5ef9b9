"""``kirigami-fab base``: triangle meshes in, a quad OBJ out; quad meshes improved; bad input refused."""
from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh

from kirigami_fab.cli.main import main
from kirigami_fab.io.obj import read_quad_obj, write_obj
from kirigami_fab.mesh import samples
from kirigami_fab.io.load import load_design


@pytest.fixture(scope="module")
def torus_stl(tmp_path_factory):
    s = samples.torus_patch(n=30)
    path = tmp_path_factory.mktemp("in") / "torus.stl"
    trimesh.Trimesh(np.asarray(s.vertices), np.asarray(s.faces), process=False).export(path)
    return path


def test_base_from_stl(tmp_path, torus_stl, capsys):
    out = tmp_path / "B.obj"
    report = tmp_path / "r.json"
    assert main(["base", str(torus_stl), "--field", "principal", "--faces", "120", "--out", str(out),
                 "--report", str(report)]) == 0
    mesh = read_quad_obj(out)
    assert abs(mesh.n_faces - 120) <= 12
    data = json.loads(report.read_text())
    assert data["field"] == "principal" and data["target"] == "principal"
    assert data["faces"] == mesh.n_faces
    assert data["quality"]["angle_dev_max"] <= 0.5
    assert "orthogonality" in out.read_text().splitlines()[1]
    printed = capsys.readouterr().out
    assert str(out) in printed
    assert f"next: kirigami-fab solve {out} --reference {torus_stl} --out DIR" in printed   # the input surface for Pr-Err


def test_guide_and_arap_fields(tmp_path, torus_stl):
    for args in (["--field", "guide", "--guide", "0,0,1"], ["--field", "arap", "--iterations", "5"],
                 ["--boundary", "rectangle", "--max-distortion", "3"]):
        out = tmp_path / "B.obj"
        assert main(["base", str(torus_stl), *args, "--faces", "80", "--out", str(out)]) == 0
        assert read_quad_obj(out).n_faces > 60


def test_quad_input_is_improved(tmp_path, torus_stl):
    from kirigami_fab.basemesh.quality import angle_deviation

    rough = tmp_path / "rough.obj"
    assert main(["base", str(torus_stl), "--faces", "80", "--iterations", "0", "--out", str(rough)]) == 0
    before = read_quad_obj(rough)
    out = tmp_path / "better.obj"
    assert main(["base", str(rough), "--reference", str(torus_stl), "--target", "orthogonal", "--out", str(out)]) == 0
    after = read_quad_obj(out)
    np.testing.assert_array_equal(after.faces, before.faces)
    assert angle_deviation(after.vertices, after.faces).max() < 0.2 * angle_deviation(before.vertices, before.faces).max()


@pytest.mark.parametrize("content,expected", [("", "empty file"), ("v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", "line 2"),
                                              ("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n",
                                               "non-manifold")])
def test_bad_input_exits_2_with_one_line(tmp_path, capsys, content, expected):
    bad = tmp_path / "bad.obj"
    bad.write_text(content)
    out = tmp_path / "B.obj"
    assert main(["base", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and expected in err and str(bad) in err
    assert not out.exists()


def test_bad_options(tmp_path, torus_stl, capsys):
    out = tmp_path / "B.obj"
    assert main(["base", str(torus_stl), "--out", str(tmp_path / "B.stl")]) == 2
    assert "give a .obj path" in capsys.readouterr().err
    assert main(["base", str(torus_stl), "--faces", "2", "--out", str(out)]) == 2
    capsys.readouterr()
    assert main(["base", str(torus_stl), "--guide", "1,2", "--out", str(out)]) == 2   # one line, no usage block
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--guide" in err and "usage:" not in err
    assert not out.exists()


def test_load_design(tmp_path, torus_stl):
    # triangle file -> generated base mesh
    mesh = load_design(torus_stl, faces=100)
    assert abs(mesh.n_faces - 100) <= 10 and (mesh.valence[~mesh.boundary_vertices] == 4).all()
    # quad OBJ -> passes through unchanged
    path = tmp_path / "q.obj"
    write_obj(path, mesh.vertices, mesh.faces)
    again = load_design(path)
    np.testing.assert_array_equal(again.faces, mesh.faces)
    np.testing.assert_allclose(again.vertices, mesh.vertices, rtol=1e-9, atol=1e-9)


def test_base_writes_the_cuts_and_solve_closes_them(tmp_path, capsys):
    """A ring (annulus) needs one cut to unfold: ``base`` writes it as an OBJ polyline, ``solve``
    reads it and closes it in M (converged), the outline of M-bar is the ring cut open."""
    from kirigami_fab.io.obj import read_obj_polylines

    s = samples.torus_band(R=300.0, r=30.0, half_angle_deg=40.0)
    stl = tmp_path / "band.stl"
    trimesh.Trimesh(np.asarray(s.vertices), np.asarray(s.faces), process=False).export(stl)
    base = tmp_path / "B.obj"
    assert main(["base", str(stl), "--faces", "160", "--out", str(base)]) == 0
    cuts = read_obj_polylines(base)
    assert len(cuts) == 1
    mesh = read_quad_obj(base)
    assert mesh.n_boundary_loops == 2 and mesh.euler_characteristic == 0
    assert main(["solve", str(base), "--type", "B", "--out", str(tmp_path / "out"), "--no-preview", "--quiet"]) == 0
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    assert report["parameters"]["cuts"] == [c.tolist() for c in cuts]


def test_base_for_cb_writes_a_mesh_cb_accepts(tmp_path):
    """A closed sphere: ``--for CB`` writes a layout that can be coloured as a checkerboard across its
    seams, at two face counts (the default layout, slits at the field's singularities, may or may not
    be: that depends on where the seams fall)."""
    from kirigami_fab.io.obj import read_obj_polylines
    from kirigami_fab.kinds.kind_check import kind_problem

    s = samples.icosphere(subdivisions=3)
    stl = tmp_path / "sphere.stl"
    trimesh.Trimesh(np.asarray(s.vertices), np.asarray(s.faces), process=False).export(stl)
    for faces in (200, 300):
        for_cb = tmp_path / f"B_cb_{faces}.obj"
        assert main(["base", str(stl), "--faces", str(faces), "--for", "CB", "--out", str(for_cb)]) == 0
        assert kind_problem(read_quad_obj(for_cb), read_obj_polylines(for_cb), "CB") is None
    assert main(["solve", str(for_cb), "--type", "CB", "--iterations", "0", "--out", str(tmp_path / "out"),
                 "--no-preview", "--quiet"]) in (0, 1)       # accepted (not refused with exit 2)


def test_non_manifold_vertex_and_collapsed_triangle_are_repaired_with_a_note(tmp_path, capsys):
    """Models from the web with one non-manifold vertex (and CAD tessellations with a collapsed
    triangle) get a base mesh, each repair said in a note; before, `base` refused them."""
    n = 12
    s = np.linspace(-60.0, 60.0, n + 1)
    x, y = np.meshgrid(s, s, indexing="xy")
    V = np.column_stack([x.ravel(), y.ravel(), 0.004 * (x.ravel() ** 2 + y.ravel() ** 2)])
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="xy")
    k = (j * (n + 1) + i).ravel()
    cells = np.column_stack([k, k + 1, k + n + 2, k + n + 1])
    centre = (n // 2) * (n + 1) + n // 2
    cells = cells[(cells[:, 0] != centre) & (cells[:, 2] != centre)]      # two fans meet at the centre only
    T = np.concatenate([cells[:, [0, 1, 2]], cells[:, [0, 2, 3]], [[5, 5, 6]]])
    path = tmp_path / "pinched.obj"
    path.write_text("".join(f"v {a} {b} {c}\n" for a, b, c in V) + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in T))
    out = tmp_path / "B.obj"
    assert main(["base", str(path), "--faces", "60", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "split 1 non-manifold vertex" in printed
    assert f"dropped 1 collapsed triangle (a corner used twice, first face {len(T) - 1} (line {len(V) + len(T)}))" \
        in printed
    assert read_quad_obj(out).n_faces >= 40


def _checkerboard_problem(mesh) -> str | None:
    """Independent of the library's check: an interior vertex of odd valence, or two faces of one
    colour across an edge, in the mesh as written (the uncut mesh: seams and cuts are closed)."""
    from collections import deque

    odd = np.flatnonzero(~mesh.boundary_vertices & (mesh.valence % 2 == 1))
    if len(odd):
        return f"vertex {odd[0]} has odd valence"
    ef = np.asarray(mesh.edge_faces)
    inner = ef[(ef >= 0).all(axis=1)]
    neighbours = [[] for _ in range(mesh.n_faces)]
    for f, g in inner:
        neighbours[f].append(g)
        neighbours[g].append(f)
    colour = np.full(mesh.n_faces, -1)
    for start in range(mesh.n_faces):
        if colour[start] >= 0:
            continue
        colour[start] = 0
        queue = deque([start])
        while queue:
            f = queue.popleft()
            for g in neighbours[f]:
                if colour[g] < 0:
                    colour[g] = 1 - colour[f]
                    queue.append(g)
    clash = inner[colour[inner[:, 0]] == colour[inner[:, 1]]]
    return f"faces {clash[0].tolist()} share an edge and a colour" if len(clash) else None


@pytest.mark.parametrize("shape", ["sphere", "torus"])
@pytest.mark.parametrize("kind", ["CB", "C"])
def test_base_for_a_checkerboard_kind_is_two_colourable_with_even_valences_across_seams_and_cuts(tmp_path, shape, kind):
    """Closed surfaces (seams across the whole lattice, cuts to open them): ``--for CB|C`` writes a mesh
    that is 2-colourable with even valences as M will be (seams and cuts closed), and solve accepts it.

    Before, C (no other layout tried) was refused on the torus, whose watertight layout could not be
    coloured (tests/mesh/test_seamless_checkerboard.py)."""
    s = samples.icosphere(subdivisions=3) if shape == "sphere" else samples.closed_torus()
    stl = tmp_path / f"{shape}.stl"
    trimesh.Trimesh(np.asarray(s.vertices), np.asarray(s.faces), process=False).export(stl)
    out = tmp_path / "B.obj"
    assert main(["base", str(stl), "--faces", "200", "--for", kind, "--out", str(out)]) == 0
    mesh = read_quad_obj(out)
    assert _checkerboard_problem(mesh) is None
    assert main(["solve", str(out), "--type", kind, "--iterations", "0", "--out", str(tmp_path / "out"),
                 "--no-preview", "--quiet"]) in (0, 1)       # accepted (not refused with exit 2)
