import numpy as np
import pytest

from kirigami_fab.errors import DesignError
from kirigami_fab.io.obj import format_obj, read_quad_obj, write_obj
from kirigami_fab.mesh.samples import flat_grid

GOOD = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\nf 1 2 3 4\nf 2 5 6 3\n"


def write(tmp_path, text, name="m.obj"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_round_trip_keeps_order(tmp_path):
    mesh = flat_grid(3, 2)
    path = tmp_path / "grid.obj"
    write_obj(path, mesh.vertices, mesh.faces)
    back = read_quad_obj(path)
    np.testing.assert_array_equal(back.faces, mesh.faces)
    np.testing.assert_allclose(back.vertices, mesh.vertices, atol=1e-9)


def test_output_is_byte_stable(tmp_path):
    mesh = flat_grid(2, 2)
    assert format_obj(mesh.vertices, mesh.faces) == format_obj(mesh.vertices.copy(), mesh.faces.copy())


def test_accepts_slashes_negative_indices_and_comments(tmp_path):
    text = "# header\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\no part\nf -4/1 -3/1 -2/1 -1/1 # face\n"
    mesh = read_quad_obj(write(tmp_path, text))
    np.testing.assert_array_equal(mesh.faces, [[0, 1, 2, 3]])


@pytest.mark.parametrize("text, fragment", [
    ("", "no faces"),
    ("v 0 0 0\nv 1 0 0\n", "no faces"),
    ("v 0 0\n", "line 1: a vertex needs 3 coordinates"),
    ("v 0 0 zero\n", "line 1: cannot parse vertex"),
    ("v 0 0 nan\n", "line 1: vertex has a NaN"),
    ("v 0 0 inf\n", "line 1: vertex has a NaN"),
    ("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n", "face 0 (line 4) has 3 vertices"),
    ("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 9\n", "line 5: face index 9 out of range"),
    ("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 x\n", "line 5: cannot parse face index"),
    ("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 0 1 2 3\n", "line 5: OBJ indices start at 1"),
    ("v 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\nf 1 2 3 4\n", "face 0 (line 5) is degenerate"),
    ("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 3\n", "face 0 (line 5) uses a vertex twice"),
    ("frobnicate 1\n", "line 1: unknown OBJ statement 'frobnicate'"),
    (GOOD.replace("f 2 5 6 3", "f 3 6 5 2"), "face 1 (line 8): orientation inconsistent with face 0"),
    (GOOD + "v 1 0 1\nv 1 1 1\nf 2 7 8 3\n", "non-manifold"),
])
def test_bad_input_is_refused_with_location(tmp_path, text, fragment):
    path = write(tmp_path, text)
    with pytest.raises(DesignError) as info:
        read_quad_obj(path)
    message = str(info.value)
    assert fragment in message
    assert str(path) in message
    assert "\n" not in message


def test_missing_and_binary_files(tmp_path):
    with pytest.raises(DesignError, match="file not found"):
        read_quad_obj(tmp_path / "nothing.obj")
    binary = tmp_path / "b.obj"
    binary.write_bytes(b"\xff\xfe\x00\x81")
    with pytest.raises(DesignError, match="not a text OBJ"):
        read_quad_obj(binary)


def test_polylines_round_trip_as_l_lines(tmp_path):
    from kirigami_fab.io.obj import read_obj_polylines

    mesh = flat_grid(3, 3)
    cuts = (np.array([0, 1, 2]), np.array([5, 9, 13, 12]))
    path = tmp_path / "B.obj"
    write_obj(path, mesh.vertices, mesh.faces, polylines=cuts)
    back = read_obj_polylines(path)
    assert [c.tolist() for c in back] == [c.tolist() for c in cuts]
    assert read_quad_obj(path).n_faces == mesh.n_faces        # the mesh reader ignores the l lines


@pytest.mark.parametrize("line, message", [("l 1", "at least 2"), ("l 1 99", "out of range"), ("l 1 x", "parse")])
def test_bad_polylines_name_the_line(tmp_path, line, message):
    from kirigami_fab.io.obj import read_obj_polylines

    mesh = flat_grid(1, 1)
    path = tmp_path / "B.obj"
    write_obj(path, mesh.vertices, mesh.faces)
    path.write_text(path.read_text() + line + "\n")
    with pytest.raises(DesignError, match=f"line 6: .*{message}"):
        read_obj_polylines(path)
