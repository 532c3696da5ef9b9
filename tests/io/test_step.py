"""STEP export of the thick plates: read back with OCP, BRepCheck, counts, volumes, boxes, names."""
from __future__ import annotations

import re
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("OCP", reason="STEP export needs cadquery's OCP (pip install kirigami_fab[step])")

from kirigami_fab.errors import ExportError  # noqa: E402
from kirigami_fab.fabrication.labels import face_label_texts  # noqa: E402
from kirigami_fab.fabrication.thicken import thicken  # noqa: E402
from kirigami_fab.io import step  # noqa: E402
from kirigami_fab.testing import flat_box_kirigami  # noqa: E402

T = 1.5


@pytest.fixture(scope="module")
def box():
    return flat_box_kirigami(3, 3, kind="B")


@pytest.fixture(scope="module")
def written(box, tmp_path_factory):
    out = tmp_path_factory.mktemp("step")
    entry = step.write_step(box, T, out, reproducible=True, fused=True)
    return out, entry


def _areas(points, faces):
    p = points[faces]
    return 0.5 * np.linalg.norm(np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1]), axis=1)


def _names(path):
    return re.findall(r"MANIFOLD_SOLID_BREP\('([^']*)'", path.read_text())


def test_files_and_manifest(box, written):
    out, entry = written
    assert entry["files"] == {"folded": "folded.step", "flat": "flat.step", "fused": "fused.step"}
    assert sorted(p.name for p in out.iterdir()) == ["flat.step", "folded.step", "fused.step"]
    assert entry["plates"] == entry["faces"] == box.topology.n_faces
    assert entry["joint"] == "mitre" and entry["side"] == "outside" and entry["thickness"] == T
    assert entry["interference"]["overlap_relative"] < 1e-6
    assert "seconds" not in entry                        # reproducible: nothing that changes run to run


@pytest.mark.parametrize("state", ["folded", "flat"])
def test_read_back_valid_solids_with_the_plates_volumes(box, written, state):
    out, entry = written
    solids = step.read_step(out / f"{state}.step")
    report = step.solid_report(solids)
    assert len(solids) == box.topology.n_faces
    assert report["valid"].all()
    model = thicken(box, T)
    plates = model.folded if state == "folded" else model.flat
    np.testing.assert_allclose(report["volumes"], plates.volumes, rtol=1e-9)
    assert report["volumes"].sum() == pytest.approx(entry[f"volume_{state}"], rel=1e-9)


def test_solids_are_named_by_the_sheet_labels(box, written):
    out, entry = written
    texts, _ = face_label_texts(box.topology)
    for state in ("folded", "flat"):
        assert _names(out / f"{state}.step") == texts
    assert entry["labels"] == {t: i for i, t in enumerate(texts)}


def test_bounding_boxes_match_M_and_Mbar(box, written):
    out, _ = written
    folded = step.solid_report(step.read_step(out / "folded.step"))["bounds"]
    flat = step.solid_report(step.read_step(out / "flat.step"))["bounds"]
    lo, hi = box.M.min(axis=0), box.M.max(axis=0)
    tol = 1e-6
    assert (folded[0] <= lo + tol).all() and (folded[1] >= hi - tol).all()       # holds all of M
    assert (folded[0] >= lo - 2 * T).all() and (folded[1] <= hi + 2 * T).all()   # and only a plate's reach more
    # flat: M-bar's outline in the plane, the thickness above it (mitres stay inside a face's slab)
    np.testing.assert_allclose(flat[0], [*box.Mbar.min(axis=0), 0.0], atol=tol)
    np.testing.assert_allclose(flat[1], [*box.Mbar.max(axis=0), T], atol=tol)


def test_flat_square_plates_volume_is_area_times_thickness(box, tmp_path):
    entry = step.write_step(box, T, tmp_path, joint="square", gaps=0.0, check=False)
    report = step.solid_report(step.read_step(tmp_path / "flat.step"))
    assert report["valid"].all()
    assert report["volumes"].sum() == pytest.approx(_areas(box.Mbar3, box.faces).sum() * T, rel=1e-9)
    assert entry["volume_flat"] == pytest.approx(report["volumes"].sum(), rel=1e-9)


def test_fused_solid(box, written):
    out, entry = written
    solids = step.read_step(out / "fused.step")
    report = step.solid_report(solids)
    assert report["valid"].all()
    # mitred plates meet face to face without overlap: the union keeps the sum of the volumes
    assert report["volumes"].sum() == pytest.approx(entry["volume_folded"], rel=1e-7)
    assert len(solids) < box.topology.n_faces


def test_reproducible_output_is_byte_identical(box, written, tmp_path):
    out, _ = written
    step.write_step(box, T, tmp_path / "a", reproducible=True, check=False)
    step.write_step(box, T, tmp_path / "b", reproducible=True, check=False, writer="occ")
    step.write_step(box, T, tmp_path / "c", reproducible=True, check=False, writer="occ")
    for name in ("folded.step", "flat.step"):
        assert (tmp_path / "a" / name).read_bytes() == (out / name).read_bytes()
        assert (tmp_path / "b" / name).read_bytes() == (tmp_path / "c" / name).read_bytes()
    assert b"2000-01-01T00:00:00" in (out / "folded.step").read_bytes()


def test_native_and_opencascade_writers_agree(box, written, tmp_path):
    """The direct writer and OpenCascade's give the same solids: valid, same volumes, boxes, names."""
    out, _ = written
    step.write_step(box, T, tmp_path, writer="occ", check=False)
    for state in ("folded", "flat"):
        native = step.solid_report(step.read_step(out / f"{state}.step"))
        occ = step.solid_report(step.read_step(tmp_path / f"{state}.step"))
        assert native["valid"].all() and occ["valid"].all()
        np.testing.assert_allclose(native["volumes"], occ["volumes"], rtol=1e-10)
        np.testing.assert_allclose(native["bounds"], occ["bounds"], atol=1e-6)
        assert _names(out / f"{state}.step") == _names(tmp_path / f"{state}.step")


def test_cb_with_a_membrane_hinge_material(tmp_path):
    r = flat_box_kirigami(4, 4, kind="CB")
    entry = step.write_step(r, "plywood1.5", tmp_path)
    assert entry["material"] == "plywood1.5" and entry["thickness"] == 1.5
    assert entry["joint"] == "square" and entry["max_hinge_gap"] > 0      # the sheet as cut, with its slots
    assert entry["side"] == ("inside" if entry["membrane_side"] == "top" else "outside")
    for state in ("folded", "flat"):
        report = step.solid_report(step.read_step(tmp_path / f"{state}.step"))
        assert report["valid"].all() and len(report["valid"]) == r.topology.n_faces
    assert {"overlap_volume", "overlap_relative", "worst_pairs", "pairs_checked"} <= set(entry["interference"])


def test_square_cut_with_corner_relief_has_no_interference(tmp_path):
    r = flat_box_kirigami(4, 4, kind="CB")
    plain = step.write_step(r, T, tmp_path / "a", side="inside", joint="square")
    relieved = step.write_step(r, T, tmp_path / "b", side="inside", joint="square", corner_relief=True)
    assert plain["interference"]["overlap_relative"] > 1e-2       # box corners collide
    assert relieved["interference"]["overlap_relative"] < 1e-6
    needs = relieved["square_cut_needs"]
    assert needs["corner_relief_applied"] and needs["max_corner_setback"] > 0.5
    assert relieved["max_hinge_gap"] == pytest.approx(needs["max_fold_gap"])


def test_mitred_cb_has_no_interference(tmp_path):
    r = flat_box_kirigami(4, 4, kind="CB")
    entry = step.write_step(r, T, tmp_path)
    assert entry["interference"]["overlap_relative"] < 1e-6
    assert step.solid_report(step.read_step(tmp_path / "folded.step"))["valid"].all()


def test_pyramids_skip_their_degenerate_tops(tmp_path):
    r = flat_box_kirigami(3, 3, kind="B", sf=0.0)
    entry = step.write_step(r, T, tmp_path)
    tops = {str(f) for f in np.flatnonzero(r.topology.face_kind == 0)}
    assert tops <= set(entry["skipped_faces"])
    solids = step.read_step(tmp_path / "folded.step")
    assert len(solids) == entry["plates"] == r.topology.n_faces - len(entry["skipped_faces"])
    assert step.solid_report(solids)["valid"].all()


def test_unwritable_output_leaves_nothing(box, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(ExportError, match="cannot create"):
        step.write_step(box, T, blocker / "out")
    assert [p.name for p in tmp_path.iterdir()] == ["file"]


def test_without_opencascade_native_works_and_fused_says_what_to_install(box, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "OCP", None)
    entry = step.write_step(box, T, tmp_path / "native", check=False)
    assert sorted(entry["files"]) == ["flat", "folded"]
    with pytest.raises(ExportError, match=r"pip install 'kirigami_fab\[step\]'"):
        step.write_step(box, T, tmp_path / "fused", fused=True)
    assert not list((tmp_path / "fused").iterdir())


def test_importing_the_step_module_does_not_load_opencascade():
    code = ("import sys, kirigami_fab.io.step, kirigami_fab.fabrication.thicken, kirigami_fab.io.export; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('OCP', 'cadquery')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
