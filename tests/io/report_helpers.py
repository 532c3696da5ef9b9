"""Designs and a headless-Chromium runner for the report.html tests."""
from __future__ import annotations

import dataclasses
import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from kirigami_fab.testing import flat_box_kirigami

#: Chromium with no network and no GPU: WebGL through SwiftShader (software)
CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-extensions",
                  "--host-resolver-rules=MAP * ~NOTFOUND", "--enable-unsafe-swiftshader", "--use-gl=angle",
                  "--use-angle=swiftshader", "--hide-scrollbars")


def chromium_path() -> str:
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    pytest.skip("chromium not found: `bash scripts/setup.sh --freecad` installs Debian's chromium")


def run_chromium(url: str, work: Path, *, screenshot: Path | None = None, net_log: Path | None = None,
                 size=(1200, 900), budget_ms: int = 8000, timeout: float = 180) -> str:
    """The DOM after the page ran (``--dump-dom``), or a screenshot; a fresh profile each time."""
    profile = work / f"profile-{len(list(work.glob('profile-*')))}"
    cmd = [chromium_path(), *CHROMIUM_FLAGS, f"--user-data-dir={profile}", f"--window-size={size[0]},{size[1]}",
           f"--virtual-time-budget={budget_ms}"]
    if net_log is not None:
        cmd += [f"--log-net-log={net_log}", "--net-log-capture-mode=Everything"]
    cmd += [f"--screenshot={screenshot}"] if screenshot is not None else ["--dump-dom"]
    proc = subprocess.run([*cmd, url], capture_output=True, text=True, timeout=timeout)
    if proc.returncode != 0:
        raise AssertionError(f"chromium exited {proc.returncode}: {proc.stderr[-3000:]}")
    return proc.stdout


def page_requests(net_log: Path) -> list[tuple[str, str]]:
    """(url, initiator) of every request the pages made (the browser's own, initiator 'not an origin', left out)."""
    log = json.loads(net_log.read_text(encoding="utf-8"))
    start = log["constants"]["logEventTypes"]["URL_REQUEST_START_JOB"]
    out = []
    for event in log["events"]:
        params = event.get("params", {})
        if event["type"] == start and "url" in params and params.get("initiator") != "not an origin":
            out.append((params["url"], str(params.get("initiator"))))
    return out


def faulty_kirigami():
    """A flat box kirigami with one face of M-bar turned inside out: (result, the face)."""
    from kirigami_fab.solver.verify import verify
    from kirigami_fab.tolerances import DEFAULT_TOLERANCES

    good = flat_box_kirigami(3, 3)
    topo = good.topology
    face = int(np.flatnonzero(topo.face_kind == 0)[4])        # the middle box's top
    Mbar = np.array(good.Mbar)
    p = Mbar[topo.faces[face]]
    Mbar[topo.faces[face][0]] = p[2] + 0.6 * (p[2] - p[0])      # corner 0 pulled past corner 2
    reference = (np.asarray(good.base.vertices), np.asarray(good.base.triangles()))
    metrics, failed, planarity = verify(good.M, Mbar, topo, good.base.faces, reference, DEFAULT_TOLERANCES)
    bad = dataclasses.replace(good, Mbar=Mbar, metrics=metrics, failed=failed, converged=not failed,
                              face_planarity=planarity)
    return bad, face
