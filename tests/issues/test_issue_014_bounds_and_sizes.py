"""Issue 14: every material key is bounded (the message states the range); designs far from
sheet size, and kerfs or hinge slots that would erase faces, are refused naming the cause."""
from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from kirigami_fab.cli.main import main
from kirigami_fab.errors import MaterialError
from kirigami_fab.fabrication import load_material
from kirigami_fab.fabrication.materials import PRESET_DIRS
from kirigami_fab.io.obj import format_obj, parse_obj
from kirigami_fab.io.solved import write_solved
from kirigami_fab.mesh.samples import flat_grid
from kirigami_fab.testing import flat_box_kirigami


def one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("kirigami-fab: error: "), err
    return lines[0]


def preset_with(tmp_path, preset: str, pattern: str, replacement: str) -> Path:
    text = (PRESET_DIRS[0] / f"{preset}.toml").read_text()
    edited, count = re.subn(pattern, replacement, text, count=1, flags=re.M)
    assert count == 1, pattern
    path = tmp_path / f"edited-{preset}.toml"
    path.write_text(edited)
    return path


@pytest.mark.parametrize("pattern,replacement,needle", [
    (r"^tab_height = .*$", "tab_height = 1e12", "layout.tab_height must be > 0 and <= 100"),
    (r"^cut_outer = \{ (.*)passes = 1 \}", r"cut_outer = { \1passes = 100000000000 }",
     "laser.cut_outer.passes must be from 1 to 100"),
    (r"^bed_width = .*$", "bed_width = 1e30", "layout.bed_width must be > 0 and <= 100000"),
    (r"^travel_speed = .*$", "travel_speed = 1e300", "laser.travel_speed must be > 0 and <= 100000"),
    (r"^s_max = .*$", "s_max = 10000000000000", "laser.s_max must be from 1 to 1000000"),
    (r"^margin = .*$", "margin = 1e9", "layout.margin must be >= 0 and <= 1000"),
])
def test_material_keys_are_bounded_with_the_range_in_the_message(tmp_path, pattern, replacement, needle):
    with pytest.raises(MaterialError, match=re.escape(needle)):
        load_material(preset_with(tmp_path, "plywood1.5", pattern, replacement))


def test_every_preset_is_within_the_bounds():
    for path in sorted(PRESET_DIRS[0].glob("*.toml")):
        load_material(path)


def test_kerf_that_erases_faces_is_refused_naming_the_face(tmp_path, capsys):
    material = preset_with(tmp_path, "paper300gsm", r"^kerf = .*$", "kerf = 5.0")
    assert main(["export", "--surface", "enneper:n=4,size=20", "--material", str(material),
                 "--out", str(tmp_path / "e"), "--quiet", "--no-preview", "--force"]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert re.search(r"kerf 5 mm .* would erase features: face \d+ of the unfolding is [\d.]+ mm wide", line)
    assert not (tmp_path / "e").exists()


def test_hinge_slots_that_erase_faces_are_refused(tmp_path, capsys):
    folder = tmp_path / "solved"
    result = flat_box_kirigami(3, 2, kind="B")          # faces 6.25 mm wide, folds up to 106 deg
    write_solved(result, folder, preview=False)
    assert main(["export", str(folder), "--material", "plywood3", "--out", str(tmp_path / "ok"), "--quiet",
                 "--no-preview"]) == 0                  # slots of about 6.5 mm take 3.3 mm off a face: it stays
    thick = preset_with(tmp_path, "plywood3", r"^membrane_thickness = .*$", "membrane_thickness = 20.0")
    assert main(["export", str(folder), "--material", str(thick), "--out", str(tmp_path / "e"), "--quiet",
                 "--no-preview"]) == 2                  # slots of about 24 mm would eat whole faces
    line = one_error_line(capsys.readouterr().err)
    assert re.search(r"hinge slots .* would erase face \d+ of the unfolding \(6.25 mm wide\)", line), line
    assert not (tmp_path / "e").exists()


def grid_obj(path: Path, across: float) -> Path:
    mesh = flat_grid(3, 3)
    vertices = np.asarray(mesh.vertices, dtype=float).copy()
    vertices[:, 2] += 0.05 * np.sin(vertices[:, 0]) * np.cos(vertices[:, 1])
    path.write_text(format_obj(vertices * across / 60.0, mesh.faces))
    return path


def test_a_design_in_metres_is_refused_naming_units_then_exported_with_them(tmp_path, capsys):
    path = grid_obj(tmp_path / "metres.obj", 0.2)
    assert main(["export", str(path), "--material", "plywood1.5", "--out", str(tmp_path / "e"), "--quiet"]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert "--units" in line and "far below a sheet" in line
    assert not (tmp_path / "e").exists()
    assert main(["export", str(path), "--units", "m", "--material", "plywood1.5", "--out", str(tmp_path / "e"),
                 "--quiet", "--no-preview", "--force"]) == 0
    manifest = json.loads((tmp_path / "e" / "manifest.json").read_text())
    assert manifest["through_cut_length_mm"] > 200          # metres, now in mm: not "cut 0.00 m"


@pytest.mark.parametrize("units,factor", [("cm", 10.0), ("in", 25.4)])
def test_units_scale_the_input_to_mm(tmp_path, units, factor):
    path = grid_obj(tmp_path / "g.obj", 6.0)
    for given in ("mm", units):
        assert main(["solve", str(path), "--units", given, "--out", str(tmp_path / given), "--quiet",
                     "--no-preview"]) in (0, 1)
    a = parse_obj((tmp_path / "mm" / "B.obj").read_text())[0]
    b = parse_obj((tmp_path / units / "B.obj").read_text())[0]
    assert np.ptp(b, axis=0).max() == pytest.approx(factor * np.ptp(a, axis=0).max(), rel=1e-3)


def test_solve_of_a_tiny_design_warns_naming_units(tmp_path, capsys):
    path = grid_obj(tmp_path / "tiny.obj", 0.2)
    assert main(["solve", str(path), "--out", str(tmp_path / "o"), "--quiet", "--no-preview"]) in (0, 1)
    warnings = [line for line in capsys.readouterr().err.splitlines() if "warning" in line]
    assert len(warnings) == 1 and "--units" in warnings[0] and "0.2 mm across" in warnings[0]
