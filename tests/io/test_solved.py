"""A solved folder reads back: every key that write_solved writes is one read_solved accepts."""
from __future__ import annotations

import json

import numpy as np

from kirigami_fab import parse_surface, solve
from kirigami_fab.io.solved import REPORT_KEYS, read_solved, write_solved


def test_every_written_report_key_reads_back(tmp_path):
    result = solve(parse_surface("torus:n=4"), "B")
    write_solved(result, tmp_path / "out")
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    assert set(report) <= REPORT_KEYS, sorted(set(report) - REPORT_KEYS)
    assert report["timings"] and all(seconds >= 0 for seconds in report["timings"].values())
    back = read_solved(tmp_path / "out")
    assert np.array_equal(back.faces, result.faces)
    assert np.allclose(back.M, result.M, atol=1e-6)
