"""Fuzz and kill campaign against the real CLI (issue 14); prints the figures.

    python benchmarks/fault_campaign.py [--inputs 200] [--kills 40] [--seed 14]

Fuzz: random small OBJ / STL files (kirigami_fab.testing.fault_mesh_file: valid grids and each
degenerate defect, at scales from 1e-200 to 1e160) through ``solve``, ``export`` and ``base``.
A crash is a signal, a traceback, an exit code other than 0/1/2, more than one stderr line that
is not a warning, or exit 2 without exactly one error line. Kill: ``export`` of a new set over
an old one, SIGTERM or SIGKILL at a random moment (a third of them inside the final swap); a
mixed set is a folder that is neither the complete old nor the complete new set.
"""
from __future__ import annotations

import argparse
import collections
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
CLI = [sys.executable, "-m", "kirigami_fab.cli.main"]

from kirigami_fab.io.output_set import FAULT_PAUSE_VARIABLE  # noqa: E402
from kirigami_fab.io.solved import write_solved  # noqa: E402
from kirigami_fab.testing import (  # noqa: E402
    FAULT_DEFECTS, FAULT_FORMATS, clean_exit_problem, fault_mesh_file, flat_box_kirigami)

SCALES = (1e-200, 1e-6, 0.2, 1.0, 5.0, 20.0, 1e4, 1e10, 1e100, 1e160)
COMMAND_ARGS = {
    "solve": ["--iterations", "3", "--quiet", "--no-preview"],
    "export": ["--formats", "svg", "--no-preview", "--quiet", "--force"],
    "base": ["--faces", "16", "--iterations", "2"],
}


def fuzz(rng: random.Random, folder: Path, n: int):
    codes, problems = collections.Counter(), []
    for k in range(n):
        command = rng.choice(sorted(COMMAND_ARGS))
        case = dict(nu=rng.randint(1, 4), nv=rng.randint(1, 4), bumps=rng.choice([0.0, 0.05, 0.3, 1.0]),
                    scale=rng.choice(SCALES), defect=rng.choice(FAULT_DEFECTS), fmt=rng.choice(FAULT_FORMATS),
                    seed=k)
        name, data = fault_mesh_file(**case)
        work = folder / f"fuzz{k:04d}"
        work.mkdir()
        (work / name).write_bytes(data)
        out = work / ("out.obj" if command == "base" else "out")
        try:
            done = subprocess.run([*CLI, command, str(work / name), "--out", str(out), *COMMAND_ARGS[command]],
                                  env=ENV, capture_output=True, text=True, timeout=600)
            code, err = done.returncode, done.stderr
        except subprocess.TimeoutExpired:
            code, err = 999, "timeout"
        codes[code] += 1
        problem = clean_exit_problem(code, err) or ("left a staging folder" if any(
            p.name.startswith(".") for p in work.iterdir()) else None)
        if problem:
            problems.append((problem, command, case, err.strip()[-300:]))
    return codes, problems


def export(solved: Path, out: Path, fmt: str, pause: float = 0.0, check=True):
    env = {**ENV, FAULT_PAUSE_VARIABLE: str(pause)} if pause else ENV
    return subprocess.Popen([*CLI, "export", str(solved), "--out", str(out), "--formats", fmt, "--no-preview",
                             "--quiet", "--reproducible"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def snapshot(folder: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())} if folder.is_dir() else {}


def kills(rng: random.Random, folder: Path, n: int):
    solved = folder / "solved"
    write_solved(flat_box_kirigami(3, 2, kind="B"), solved, preview=False)
    refs = {}
    for fmt in ("svg", "dxf"):
        export(solved, folder / f"ref-{fmt}", fmt).communicate()
        refs[fmt] = snapshot(folder / f"ref-{fmt}")
    outcomes, mixed, dirty = collections.Counter(), 0, 0
    out = folder / "out"
    for k in range(n):
        if snapshot(out) != refs["svg"]:
            export(solved, out, "svg").communicate()
        sig = rng.choice([signal.SIGTERM, signal.SIGKILL])
        in_swap = k % 3 == 0
        proc = export(solved, out, "dxf", pause=1.0 if in_swap else 0.0)
        if in_swap:                                   # wait for the complete stage, then kill in the pauses
            deadline = time.monotonic() + 120
            while not list(folder.glob(".out.staging-*/manifest.json")) and time.monotonic() < deadline:
                time.sleep(0.01)
            time.sleep(rng.uniform(0.0, 2.0))
        else:
            time.sleep(rng.uniform(0.0, 3.0))
        proc.send_signal(sig)
        proc.communicate()
        found = snapshot(out)
        if found == refs["svg"]:
            outcomes["old"] += 1
        elif found == refs["dxf"]:
            outcomes["new"] += 1
        else:
            mixed += 1
        if proc.returncode == 143 and any(p.name.startswith(".out.") for p in folder.iterdir()):
            dirty += 1                                # SIGTERM must clean up on the way out
    export(solved, out, "dxf").communicate()         # the next run cleans the killed runs' stages
    leftovers = [p.name for p in folder.iterdir() if p.name.startswith(".")]
    return outcomes, mixed, dirty, leftovers, snapshot(out) == refs["dxf"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--inputs", type=int, default=200)
    parser.add_argument("--kills", type=int, default=40)
    parser.add_argument("--seed", type=int, default=14)
    args = parser.parse_args()
    rng = random.Random(args.seed)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        codes, problems = fuzz(rng, Path(tmp), args.inputs)
        fuzz_seconds = time.perf_counter() - start
        (Path(tmp) / "kill").mkdir()
        start = time.perf_counter()
        outcomes, mixed, dirty, leftovers, final_ok = kills(rng, Path(tmp) / "kill", args.kills)
        kill_seconds = time.perf_counter() - start
    print(f"fuzz: {args.inputs} inputs tried in {fuzz_seconds:.0f} s (load {load:.1f}); exit codes "
          f"{dict(sorted(codes.items()))}; crashes {len(problems)}")
    for problem, command, case, err in problems[:20]:
        print(f"  {problem}: {command} {case}: {err}")
    print(f"kill: {args.kills} kills in {kill_seconds:.0f} s; folder held the old set {outcomes['old']}, the new set "
          f"{outcomes['new']}, mixed sets {mixed}; SIGTERM runs that left a stage {dirty}; leftovers after the next "
          f"run {len(leftovers)}; next run completed {final_ok}")


if __name__ == "__main__":
    main()
