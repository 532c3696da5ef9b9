"""Golden STEP files of the native writer (no OpenCascade needed): a one-box B kirigami, 1.5 mm plates.

Regenerate after a deliberate change with KIRIGAMI_FAB_UPDATE_GOLDEN=1 (and check the diff).
"""
from __future__ import annotations

from pathlib import Path

import pytest

from kirigami_fab.io.step import write_step
from kirigami_fab.testing import assert_matches_golden, flat_box_kirigami

GOLDEN = Path(__file__).resolve().parents[1] / "golden"


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    out = tmp_path_factory.mktemp("golden-step")
    write_step(flat_box_kirigami(1, 1, kind="B"), 1.5, out, reproducible=True, check=False)
    return out


@pytest.mark.parametrize("state", ["folded", "flat"])
def test_golden_step(written, state):
    data = (written / f"{state}.step").read_bytes()
    path = GOLDEN / f"box1x1-B-t1.5-{state}.step"
    assert_matches_golden(data, path)


def test_no_orphaned_golden_step_files():
    present = {p.name for p in GOLDEN.iterdir() if p.name.startswith("box1x1-B-t1.5-")}
    assert present == {"box1x1-B-t1.5-folded.step", "box1x1-B-t1.5-flat.step"}
