"""Golden STEP files of the native writer (no OpenCascade needed): a one-box B kirigami, 1.5 mm plates.

Regenerate after a deliberate change with KIRIGAMI_FAB_UPDATE_GOLDEN=1 (and check the diff).
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from kirigami_fab.io.step import reals_on_grid, write_step
from kirigami_fab.testing import assert_matches_golden, flat_box_kirigami

GOLDEN = Path(__file__).resolve().parents[1] / "golden"
THICKNESS = 1.5
STATES = ("folded", "flat")


def _write(result, out, thickness=THICKNESS) -> Path:
    write_step(result, thickness, out, reproducible=True, check=False)
    return out


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    return _write(flat_box_kirigami(1, 1, kind="B"), tmp_path_factory.mktemp("golden-step"))


@pytest.mark.parametrize("state", STATES)
def test_golden_step(written, state):
    assert_matches_golden((written / f"{state}.step").read_bytes(), GOLDEN / f"box1x1-B-t1.5-{state}.step")


def test_last_ulp_noise_upstream_does_not_change_the_bytes(written, tmp_path):
    """Other numpy/BLAS builds round differently in the last bits: such noise must not reach the file."""
    result = flat_box_kirigami(1, 1, kind="B")
    rng = np.random.default_rng(7)

    def jitter(x):                               # every coordinate moved by 0 to 4 ulps either way
        x = np.array(x, dtype=np.float64)
        for _ in range(4):
            x = np.nextafter(x, x + rng.choice([-np.inf, 0.0, np.inf], size=x.shape))
        return x

    noisy = dataclasses.replace(result, M=jitter(result.M), Mbar=jitter(result.Mbar))
    assert not np.array_equal(noisy.M, result.M)
    out = _write(noisy, tmp_path)
    for state in STATES:
        assert (out / f"{state}.step").read_bytes() == (written / f"{state}.step").read_bytes(), state


def test_a_micron_of_thickness_changes_the_bytes(written, tmp_path):
    """The grid is fine enough that a real change of geometry (1e-6 mm) fails the golden test."""
    out = _write(flat_box_kirigami(1, 1, kind="B"), tmp_path, thickness=THICKNESS + 1e-6)
    for state in STATES:
        assert (out / f"{state}.step").read_bytes() != (written / f"{state}.step").read_bytes(), state


def test_opencascade_text_gets_its_reals_on_the_grid():
    """OpenCascade's own numbers (12 digits, its arithmetic) are rounded too; strings, ids, integers are not."""
    text = ("HEADER;\nFILE_NAME('t1.5000000000001.step','2000-01-01T00:00:00');\nENDSEC;\nDATA;\n"
            "#5 = CARTESIAN_POINT('p 2.0000000000001',(4.9E-33,-0.,15.000000000004));\n"
            "#6 = DIRECTION('',(0.514495755427526,-1.387778780781E-17,\n  0.6859943405700355));\n"
            "#7 = ( LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.) );\n"
            "#8 = UNCERTAINTY_MEASURE_WITH_UNIT(LENGTH_MEASURE(1.E-07),#7,'it''s 3.14159265358979');\n"
            "#9 = APPLICATION_PROTOCOL_DEFINITION('x','y',2000,#12);\nENDSEC;\n")
    assert reals_on_grid(text) == (
        "HEADER;\nFILE_NAME('t1.5000000000001.step','2000-01-01T00:00:00');\nENDSEC;\nDATA;\n"
        "#5 = CARTESIAN_POINT('p 2.0000000000001',(0.0,0.0,15.0));\n"
        "#6 = DIRECTION('',(0.514495755428,0.0,\n  0.68599434057));\n"
        "#7 = ( LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.) );\n"
        "#8 = UNCERTAINTY_MEASURE_WITH_UNIT(LENGTH_MEASURE(1.E-07),#7,'it''s 3.14159265358979');\n"
        "#9 = APPLICATION_PROTOCOL_DEFINITION('x','y',2000,#12);\nENDSEC;\n")


def test_no_orphaned_golden_step_files():
    present = {p.name for p in GOLDEN.iterdir() if p.name.startswith("box1x1-B-t1.5-")}
    assert present == {"box1x1-B-t1.5-folded.step", "box1x1-B-t1.5-flat.step"}
