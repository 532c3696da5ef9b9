"""report.html of a Fig. 1-size design: file size, time to write it, time for Chromium to draw it.

    python benchmarks/report_bench.py [--surface enneper:n=40] [--material paper300gsm]
                                      [--shots FOLDER] [--runs 3]

Solves the design (or reads --solved DIR), writes report.html with the sheets of an export, then
opens it in headless Chromium (software WebGL, no network) and prints the page's own time from
navigation start to the drawn model (``data-load-ms``) and the browser's wall time. With --shots
it saves screenshots of the page at t = 0, 0.5 and 1 there.
"""
from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-extensions",
         "--host-resolver-rules=MAP * ~NOTFOUND", "--enable-unsafe-swiftshader", "--use-gl=angle",
         "--use-angle=swiftshader", "--hide-scrollbars")


def chromium(args, work: Path) -> tuple[str, float]:
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        sys.exit("chromium not found (Debian: apt-get install chromium)")
    profile = Path(tempfile.mkdtemp(prefix="profile-", dir=work))
    start = time.perf_counter()
    out = subprocess.run([exe, *FLAGS, f"--user-data-dir={profile}", *args], capture_output=True, text=True,
                         timeout=300).stdout
    return out, time.perf_counter() - start


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--surface", default="enneper:n=40")
    parser.add_argument("--solved", type=Path, help="a solved folder to use instead of solving")
    parser.add_argument("--material", default="paper300gsm")
    parser.add_argument("--shots", type=Path, help="save screenshots at t = 0, 0.5, 1 here")
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()

    from kirigami_fab.cli.report import sheets_for
    from kirigami_fab.fabrication import load_material
    from kirigami_fab.io.report_html import write_report_html
    from kirigami_fab.io.solved import read_solved

    work = Path(tempfile.mkdtemp(prefix="report-bench-"))
    if args.solved:
        result = read_solved(args.solved)
    else:
        from kirigami_fab.mesh.surfaces import parse_surface
        from kirigami_fab import solve

        result = solve(parse_surface(args.surface), "B")
    topo = result.topology
    print(f"design: {args.solved or args.surface}: {topo.n_vertices} vertices, {topo.n_faces} faces, "
          f"{'converged' if result.converged else 'NOT converged'}")
    for label, material in (("without sheets", None), (f"with sheets ({args.material})", args.material)):
        start = time.perf_counter()
        layout, manifest = sheets_for(result, load_material(material)) if material else (None, None)
        laid_out = time.perf_counter()
        page = write_report_html(work / f"report-{'sheets' if material else 'model'}.html", result,
                                 layout=layout, manifest=manifest)
        seconds = time.perf_counter() - laid_out
        print(f"report.html {label}: {page.stat().st_size / 1e6:.2f} MB, page written in {seconds:.2f} s"
              + (f" after {laid_out - start:.2f} s of sheet layout ({len(layout.sheets)} sheet(s), "
                 f"{len(layout.parts)} part(s))" if layout else ""))
    url = page.as_uri()
    for run in range(args.runs):
        dom, wall = chromium(["--dump-dom", url], work)
        status = re.search(r'data-status="(\w[\w-]*)"', dom)
        load = re.search(r'data-load-ms="(\d+)"', dom)
        print(f"chromium run {run + 1}: status {status.group(1) if status else '?'}, page drawn "
              f"{load.group(1) if load else '?'} ms after navigation start, browser wall {wall:.2f} s")
    if args.shots:
        args.shots.mkdir(parents=True, exist_ok=True)
        for t in ("0", "0.5", "1"):
            shot = args.shots / f"report-t{t}.png"
            chromium(["--window-size=1400,1000", "--virtual-time-budget=15000", f"--screenshot={shot}",
                      f"{url}#t={t}"], work)
            print(f"screenshot t = {t}: {shot}")
        shot = args.shots / "report-sheets-and-guide.png"
        chromium(["--window-size=1400,6000", "--virtual-time-budget=15000", f"--screenshot={shot}", url], work)
        print(f"screenshot of the whole page: {shot}")
    shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
