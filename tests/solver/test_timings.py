"""Phase timings of a solve (solver.timings): exclusive phases that add up to the total, in the
result and in report.json."""
import json
import time

import pytest

from kirigami_fab import parse_surface, solve
from kirigami_fab.io.solved import write_solved
from kirigami_fab.solver import timings
from kirigami_fab.solver.timings import Timings


def test_nested_phases_are_not_counted_twice():
    recorder = Timings()
    with recorder.active():
        with timings.phase("outer"):
            time.sleep(0.02)
            with timings.phase("inner"):
                time.sleep(0.03)
        timings.add("measured", 0.5)          # measured elsewhere: counted out of the current stage
        time.sleep(0.01)
        timings.lap("stage")
    out = recorder.as_dict()
    assert out["inner"] >= 0.03 and 0.02 <= out["outer"] < 0.03 + 0.02
    assert out["measured"] == 0.5
    # the stage is the time since the start less every phase inside it (negative here: the 0.5 s
    # were not spent in this recorder's time), so the phases always add up to the total
    parts = sum(v for k, v in out.items() if k != "total")
    assert parts == pytest.approx(out["total"], abs=1e-3)


def test_no_recorder_no_cost():
    with timings.phase("anything") as recorder:
        assert recorder is None
    timings.lap("nothing")
    timings.add_lm({"factor": 1.0})


def test_a_solve_reports_its_phases(tmp_path):
    result = solve(parse_surface("ellipsoid:n=4"), "B")
    t = result.timings
    for name in ("topology", "flatten", "correspondence", "init", "prefit", "lm_assemble", "lm_factor",
                 "lm_solve", "verify", "collisions", "total"):
        assert name in t and t[name] >= 0.0, name
    assert sum(v for k, v in t.items() if k != "total") == pytest.approx(t["total"], abs=1e-3)
    assert t["total"] <= result.seconds + 0.1
    write_solved(result, tmp_path, preview=False)
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["timings"] == t
