"""``kirigami-fab solve B.obj --reference INPUT``: the base vertices stay on, and Pr-Err is measured against, INPUT."""
from __future__ import annotations

import json

import numpy as np
import pytest

from kirigami_fab.cli.main import main
from kirigami_fab.io.obj import read_quad_obj, write_obj
from kirigami_fab.mesh.proximity import TriangleProximity
from kirigami_fab.mesh.surfaces import parse_surface

OFFSET = 0.01         # of the diagonal: the base mesh's largest distance from the true surface


@pytest.fixture(scope="module")
def off_surface(tmp_path_factory):
    """(base mesh OBJ moved off the surface along its normals, true surface OBJ, its proximity, diagonal)."""
    design = parse_surface("enneper:n=8")
    base = design.base_mesh()
    vertices = np.asarray(base.vertices)
    diagonal = float(np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0)))
    wave = np.sin(6.0 * vertices[:, 0] / diagonal)[:, None]
    moved = vertices + OFFSET * diagonal * wave * np.asarray(base.vertex_normals)
    folder = tmp_path_factory.mktemp("ref")
    write_obj(folder / "off.obj", moved, np.asarray(base.faces))
    ref_vertices, ref_triangles = design.reference_triangles()
    write_obj(folder / "surface.obj", ref_vertices, ref_triangles)
    return folder / "off.obj", folder / "surface.obj", TriangleProximity(ref_vertices, ref_triangles), diagonal


def largest_distance(proximity, points, diagonal) -> float:
    points = np.asarray(points)
    return float(np.linalg.norm(proximity.closest(points)[0] - points, axis=1).max() / diagonal)


def solve(tmp_path, base_obj, *extra):
    out = tmp_path / f"out{len(extra)}"
    code = main(["solve", str(base_obj), *map(str, extra), "--out", str(out), "--no-preview", "--no-report", "--quiet"])
    return code, read_quad_obj(out / "B.obj").vertices, json.loads((out / "report.json").read_text())["metrics"]


def test_reference_pulls_the_base_mesh_onto_it(tmp_path, off_surface):
    base_obj, surface_obj, proximity, diagonal = off_surface
    assert largest_distance(proximity, read_quad_obj(base_obj).vertices, diagonal) > 0.5 * OFFSET
    _, alone, _ = solve(tmp_path, base_obj)
    assert largest_distance(proximity, alone, diagonal) > 0.5 * OFFSET       # without it: B.obj is the surface
    code, held, metrics = solve(tmp_path, base_obj, "--reference", surface_obj)
    assert code == 0
    assert largest_distance(proximity, held, diagonal) < 0.05 * OFFSET
    assert metrics["surface_err_max"] < 0.05 * OFFSET                       # Pr-Err is against the reference


def test_reference_in_other_units(tmp_path, off_surface):
    base_obj, surface_obj, proximity, diagonal = off_surface
    inch = tmp_path / "surface_inch.obj"
    write_obj(inch, proximity.vertices / 25.4, proximity.triangles)
    code, held, _ = solve(tmp_path, base_obj, "--reference", inch, "--reference-units", "in")
    assert code == 0 and largest_distance(proximity, held, diagonal) < 0.05 * OFFSET


@pytest.mark.parametrize("content,expected", [("", "empty file"), ("v 0 0 0\nv 1 0 0\n", "no faces"),
                                              ("v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", "line 2")])
def test_bad_reference_exits_2_with_one_line(tmp_path, off_surface, capsys, content, expected):
    bad = tmp_path / "bad.obj"
    bad.write_text(content)
    out = tmp_path / "out"
    assert main(["solve", str(off_surface[0]), "--reference", str(bad), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and expected in err and str(bad) in err and "--reference" in err
    assert not out.exists()
