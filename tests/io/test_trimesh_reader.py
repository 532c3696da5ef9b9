"""Triangle / mixed mesh reading (STL, OBJ, PLY): round trips and refusal of bad files."""
from __future__ import annotations

import numpy as np
import pytest
import trimesh

from kirigami_fab.errors import DesignError
from kirigami_fab.io.trimesh_reader import read_tri_surface
from kirigami_fab.mesh.samples import torus_patch


@pytest.fixture(scope="module")
def surface():
    return torus_patch(n=8)


def _export(surface, path, **kw):
    trimesh.Trimesh(np.asarray(surface.vertices), np.asarray(surface.faces), process=False).export(path, **kw)


@pytest.mark.parametrize("name,kw", [("m.stl", {}), ("m_ascii.stl", {"file_type": "stl_ascii"}), ("m.ply", {}),
                                     ("m_ascii.ply", {"encoding": "ascii"}), ("m.obj", {})])
def test_round_trip(tmp_path, surface, name, kw):
    path = tmp_path / name
    _export(surface, path, **kw)
    back = read_tri_surface(path)
    assert back.n_faces == surface.n_faces
    assert back.n_vertices == surface.n_vertices          # STL soup welded back
    assert back.area == pytest.approx(surface.area, rel=1e-6)
    assert back.is_disk
    # same geometry: every input vertex has a read vertex within float32 precision
    from scipy.spatial import cKDTree

    d, _ = cKDTree(back.vertices).query(surface.vertices)
    assert d.max() < 1e-4 * surface.bbox_diagonal


def test_mixed_obj_is_fan_triangulated(tmp_path):
    text = "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 2 1 0\nv 1 1 0\nv 0 1 0\nv 1 2 0\n" \
           "f 1 2 5 6\nf 2 3 4 5\nf 6 5 7\n"
    path = tmp_path / "mixed.obj"
    path.write_text(text)
    s = read_tri_surface(path)
    assert s.n_faces == 2 + 2 + 1
    assert s.area == pytest.approx(1 + 1 + 0.5)
    assert (s.face_normals[:, 2] > 0).all()


def _one_line(exc: DesignError) -> str:
    message = str(exc)
    assert "\n" not in message
    return message


BAD_OBJ = {
    "empty.obj": ("", "empty file"),
    "nan.obj": ("v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n", "line 3"),
    "range.obj": ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n", "line 4"),
    "garbage.obj": ("v 0 0 0\nhello world\n", "line 2"),
    "vertices_only.obj": ("v 0 0 0\nv 1 0 0\n", "no faces"),
    "degenerate.obj": ("v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 4\nf 2 3 4\nf 1 3 2\n", "face 2 (line 7)"),
    "repeated.obj": ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 2\n", "face 0 (line 4) uses a vertex twice"),
    # three triangles on the edge 1-2
    "nonmanifold_edge.obj": ("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n",
                             "non-manifold"),
    # two fans touching in vertex 1 only
    "nonmanifold_vertex.obj": ("v 0 0 0\nv 1 0 0\nv 0 1 0\nv -1 0 0\nv 0 -1 0\nf 1 2 3\nf 1 4 5\n",
                               "vertex 0 is non-manifold"),
    "orientation.obj": ("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\nf 1 4 3\n", "orientation"),
}


@pytest.mark.parametrize("name", sorted(BAD_OBJ))
def test_bad_obj_refused(tmp_path, name):
    text, expected = BAD_OBJ[name]
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(DesignError) as info:
        read_tri_surface(path)
    message = _one_line(info.value)
    assert str(path) in message and expected in message


def test_orientation_names_the_polygon_of_a_mixed_file(tmp_path):
    # the quad (face 0, line 5) and the flipped triangle (face 1, line 6)
    path = tmp_path / "flip.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\nf 4 3 1\n")
    with pytest.raises(DesignError, match=r"face 1 \(line 6\)"):
        read_tri_surface(path)


def test_bad_binary_files_refused(tmp_path, surface):
    cases = {}
    (tmp_path / "empty.stl").write_bytes(b"")
    cases["empty.stl"] = "empty"
    (tmp_path / "blank.ply").write_text("  \n")
    cases["blank.ply"] = "empty"
    (tmp_path / "junk.ply").write_bytes(b"ply\nformat ascii 1.0\nelement vertex 2\n")
    cases["junk.ply"] = "cannot parse PLY"
    (tmp_path / "junk.stl").write_bytes(b"solid x\nfacet normal 0 0 1\n garbage\n")
    cases["junk.stl"] = "cannot parse STL"
    (tmp_path / "noise.stl").write_bytes(bytes(range(256)) * 3)
    cases["noise.stl"] = str(tmp_path / "noise.stl")
    # NaN in a PLY vertex
    ply = ("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
           "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\nnan 1 0\n3 0 1 2\n")
    (tmp_path / "nan.ply").write_text(ply)
    cases["nan.ply"] = "vertex 2 has a NaN"
    # a degenerate STL facet
    (tmp_path / "flat.stl").write_text("solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                                       "vertex 2 0 0\nendloop\nendfacet\nendsolid s\n")
    cases["flat.stl"] = "face 0 is degenerate"
    (tmp_path / "mesh.step").write_text("ISO-10303-21;")
    cases["mesh.step"] = "unsupported mesh format"
    cases["missing.stl"] = "file not found"
    (tmp_path / "folder.ply").mkdir()
    cases["folder.ply"] = "folder"
    for name, expected in cases.items():
        with pytest.raises(DesignError) as info:
            read_tri_surface(tmp_path / name)
        message = _one_line(info.value)
        assert expected in message, (name, message)
        assert str(tmp_path / name) in message


def test_ply_quads_and_stl_faces_are_named(tmp_path):
    # a PLY whose second polygon repeats a vertex: named by its PLY face index
    ply = ("ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
           "element face 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n"
           "4 0 1 2 3\n3 0 2 2\n")
    (tmp_path / "rep.ply").write_text(ply)
    with pytest.raises(DesignError, match=r"face 1 uses a vertex twice"):
        read_tri_surface(tmp_path / "rep.ply")
