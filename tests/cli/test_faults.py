"""Fault tests that drive the real CLI end to end in subprocesses (issue 14).

- a bounded hypothesis fuzzer of small OBJ / STL files, valid and degenerate: every run ends
  with exit 0, 1 or 2, at most one stderr line that is not a warning (exactly one on exit 2),
  never a traceback, never a signal;
- kill tests: SIGTERM and SIGKILL at random moments, including inside the final swap: the
  output folder holds the complete old set or the complete new one, and the next run cleans up;
- two writers to one folder: one of them is refused in one line.
The larger campaign (more inputs and kills, figures printed) is benchmarks/fault_campaign.py.
"""
from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import kirigami_fab
from kirigami_fab.io.output_set import FAULT_PAUSE_VARIABLE
from kirigami_fab.io.solved import write_solved
from kirigami_fab.testing import FAULT_DEFECTS, FAULT_FORMATS, clean_exit_problem, fault_mesh_file, flat_box_kirigami

ROOT = Path(kirigami_fab.__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
CLI = [sys.executable, "-m", "kirigami_fab.cli.main"]
SCALES = (1e-200, 1e-6, 0.2, 5.0, 20.0, 1e4, 1e10, 1e100, 1e160)
COMMAND_ARGS = {
    "solve": ["--iterations", "3", "--quiet", "--no-preview"],
    "export": ["--formats", "svg", "--no-preview", "--quiet", "--force"],
    "base": ["--faces", "16", "--iterations", "2"],
}


def run_case(folder: Path, command: str, nu: int, nv: int, bumps: float, scale: float, defect: str, fmt: str):
    name, data = fault_mesh_file(nu, nv, bumps=bumps, scale=scale, defect=defect, fmt=fmt)
    path = folder / name
    path.write_bytes(data)
    out = folder / ("out.obj" if command == "base" else "out")
    done = subprocess.run([*CLI, command, str(path), "--out", str(out), *COMMAND_ARGS[command]], env=ENV,
                          capture_output=True, text=True, timeout=300)
    return done.returncode, done.stderr


@pytest.mark.slow
@settings(max_examples=40, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(command=st.sampled_from(sorted(COMMAND_ARGS)), nu=st.integers(1, 3), nv=st.integers(1, 3),
       bumps=st.sampled_from([0.0, 0.05, 0.3]), scale=st.sampled_from(SCALES),
       defect=st.sampled_from(FAULT_DEFECTS), fmt=st.sampled_from(FAULT_FORMATS))
def test_fuzzed_meshes_end_cleanly(tmp_path_factory, command, nu, nv, bumps, scale, defect, fmt):
    folder = tmp_path_factory.mktemp("fuzz")
    code, err = run_case(folder, command, nu, nv, bumps, scale, defect, fmt)
    problem = clean_exit_problem(code, err)
    assert problem is None, f"{problem}: {command} {defect} {fmt} {nu}x{nv} scale {scale:g}\n{err[-2000:]}"
    leftovers = [p.name for p in folder.iterdir() if p.name.startswith(".")]
    assert not leftovers, leftovers


# ---- kill tests ---------------------------------------------------------------------------------------
def export_set(folder: Path) -> dict:
    """name -> bytes of an export folder."""
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def complete_sets(tmp_path: Path, solved: Path) -> tuple[dict, dict]:
    """The old (svg) and the new (dxf) export sets of ``solved``, made without faults."""
    sets = []
    for fmt in ("svg", "dxf"):
        out = tmp_path / f"ref-{fmt}"
        subprocess.run([*CLI, "export", str(solved), "--out", str(out), "--formats", fmt, "--no-preview", "--quiet",
                        "--reproducible"], env=ENV, check=True, capture_output=True, timeout=120)
        sets.append(export_set(out))
    return sets[0], sets[1]


@pytest.fixture(scope="module")
def solved(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("solved") / "solved"
    write_solved(flat_box_kirigami(3, 2, kind="B"), folder, preview=False)
    return folder


def start_export(solved: Path, out: Path, fmt: str, pause: float = 0.0) -> subprocess.Popen:
    env = {**ENV, FAULT_PAUSE_VARIABLE: str(pause)} if pause else ENV
    return subprocess.Popen([*CLI, "export", str(solved), "--out", str(out), "--formats", fmt, "--no-preview",
                             "--quiet", "--reproducible"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


def kill_and_check(tmp_path: Path, solved: Path, old: dict, new: dict, sig: int, delay: float, pause: float) -> str:
    """Kill an export of ``new`` over ``old`` after ``delay`` s; 'old' or 'new', whichever the folder holds."""
    out = tmp_path / "out"
    if not (out / "manifest.json").exists() or export_set(out) != old:
        subprocess.run([*CLI, "export", str(solved), "--out", str(out), "--formats", "svg", "--no-preview",
                        "--quiet", "--reproducible"], env=ENV, check=True, capture_output=True, timeout=120)
    proc = start_export(solved, out, "dxf", pause)
    time.sleep(delay)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    found = export_set(out)
    assert found in (old, new), f"mixed set after signal {sig} at {delay:.2f} s: {sorted(found)}"
    if sig == signal.SIGTERM:
        # during the imports Python dies of the signal itself (-15, nothing written yet); from main() on
        # the run unwinds: exit 143, one line, no stage left behind
        assert proc.returncode in (0, -signal.SIGTERM, 143), (proc.returncode, err)
        if proc.returncode == 143:
            assert err.strip().splitlines() == ["kirigami-fab: terminated"], err
            assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out.")]
    return "old" if found == old else "new"


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_killed_exports_leave_the_old_or_the_new_set(tmp_path, solved, sig):
    old, new = complete_sets(tmp_path, solved)
    assert old != new
    rng = random.Random(14 + sig)
    seen = set()
    # random moments over the whole run, then inside the swap (paused just before / after it)
    for delay, pause in [(rng.uniform(0.05, 2.5), 0.0) for _ in range(3)] + [(rng.uniform(1.0, 4.0), 1.5)
                                                                             for _ in range(3)]:
        seen.add(kill_and_check(tmp_path, solved, old, new, sig, delay, pause))
    # the next run cleans the stages the killed ones left, takes the lock and completes
    done = subprocess.run([*CLI, "export", str(solved), "--out", str(tmp_path / "out"), "--formats", "dxf",
                           "--no-preview", "--quiet", "--reproducible"], env=ENV, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert export_set(tmp_path / "out") == new
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []


@pytest.mark.slow
def test_kill_inside_the_swap(tmp_path, solved):
    """SIGKILL while the run sleeps right before and right after the exchange of the folders."""
    old, new = complete_sets(tmp_path, solved)
    out = tmp_path / "out"
    outcomes = []
    for phase in ("before", "after"):
        subprocess.run([*CLI, "export", str(solved), "--out", str(out), "--formats", "svg", "--no-preview", "--quiet",
                        "--reproducible"], env=ENV, check=True, capture_output=True, timeout=120)
        proc = start_export(solved, out, "dxf", pause=3.0)
        stage = None
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:               # the staged set is complete when its manifest exists
            stages = list(tmp_path.glob(".out.staging-*"))
            if stages and (stages[0] / "manifest.json").exists():
                stage = stages[0]
                break
            time.sleep(0.02)
        assert stage is not None, "no complete stage appeared"
        time.sleep(0.5 if phase == "before" else 3.5)
        proc.kill()
        proc.communicate(timeout=60)
        outcomes.append(export_set(out))
    assert outcomes == [old, new]


def test_sigint_exits_130_and_cleans_up(tmp_path, solved):
    proc = start_export(solved, tmp_path / "out", "dxf", pause=3.0)
    deadline = time.monotonic() + 60
    while not list(tmp_path.glob(".out.staging-*/manifest.json")) and time.monotonic() < deadline:
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "interrupted" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_two_writers_one_is_refused_in_one_line(tmp_path, solved):
    out = tmp_path / "out"
    first = start_export(solved, out, "dxf", pause=3.0)
    deadline = time.monotonic() + 60
    while not list(tmp_path.glob(".out.staging-*")) and time.monotonic() < deadline:
        time.sleep(0.02)
    second = subprocess.run([*CLI, "export", str(solved), "--out", str(out), "--formats", "svg", "--no-preview",
                             "--quiet"], env=ENV, capture_output=True, text=True, timeout=120)
    _, first_err = first.communicate(timeout=120)
    assert first.returncode == 0, first_err
    assert second.returncode == 2
    assert second.stderr.strip().splitlines() == [
        f"kirigami-fab: error: {out}: another kirigami-fab is writing this folder; wait for it to finish or choose "
        "another output folder"]
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["formats"] == ["dxf"] and sorted(manifest["files"]) == sorted(p.name for p in out.iterdir())


@pytest.mark.slow
def test_killed_solve_leaves_the_old_or_the_new_folder(tmp_path):
    """A solve killed in its swap: export of the folder must then see one whole design, not a mix."""
    def solve(surface, out, pause=0.0):
        env = {**ENV, FAULT_PAUSE_VARIABLE: str(pause)} if pause else ENV
        return subprocess.Popen([*CLI, "solve", "--surface", surface, "--out", str(out), "--quiet", "--no-preview",
                                 "--no-report"],       # report.json holds the run's timings: compared by its counts
                                env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

    def folder_set(folder):
        files = {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.name != "report.json"}
        report = json.loads((folder / "report.json").read_text())
        return files, report["counts"], report["type"]

    refs = {}
    for surface in ("enneper:n=3", "enneper:n=4"):
        solve(surface, tmp_path / surface).communicate(timeout=300)
        refs[surface] = folder_set(tmp_path / surface)
    out = tmp_path / "out"
    for delay in (0.3, 2.5):                       # just before and just after the exchange (pause 2 s)
        solve("enneper:n=3", out).communicate(timeout=300)
        proc = solve("enneper:n=4", out, pause=2.0)
        deadline = time.monotonic() + 300
        while not list(tmp_path.glob(".out.staging-*/report.json")) and time.monotonic() < deadline:
            time.sleep(0.02)
        time.sleep(delay)
        proc.kill()
        proc.communicate(timeout=60)
        assert folder_set(out) == (refs["enneper:n=3"] if delay < 2.0 else refs["enneper:n=4"])
