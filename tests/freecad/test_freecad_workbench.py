"""The FreeCAD workbench in real FreeCAD (Debian 0.20.2): headless and GUI, as subprocesses.

* ``freecadcmd fc_headless.py``: feature object, recompute, save / re-open, inputs, exports.
* ``xvfb-run freecad fc_gui_smoke.py``: workbench, every command and task panel, screenshot.

Both load the workbench the way a user's FreeCAD does (FREECAD_USER_DATA/Mod/KirigamiFab ->
the repository) and print one summary line; freecadcmd's exit code is set by the script
(os._exit), since freecadcmd itself exits 0 after an uncaught exception.
"""
import os
import re
import shutil
import signal
import subprocess
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
pytestmark = pytest.mark.freecad


def run(cmd, env, timeout):
    """(exit code, stdout + stderr); on timeout the whole process group (Xvfb, FreeCAD) is killed."""
    proc = subprocess.Popen(cmd, env=env, cwd=str(REPO), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, _ = proc.communicate()
        pytest.fail(f"{cmd[0]} did not finish in {timeout} s:\n{out[-4000:]}")
    return proc.returncode, out


def summary(pattern, output):
    m = re.search(pattern, output)
    assert m, f"no summary line in FreeCAD's output:\n{output[-4000:]}"
    return [int(x) for x in m.groups()]


def test_headless_freecadcmd(freecad_env, require, tmp_path):
    exe = require("freecadcmd")
    env = dict(freecad_env, KIRIGAMI_TEST_OUT=str(tmp_path))
    rc, out = run([exe, str(HERE / "fc_headless.py")], env, timeout=900)
    ran, failures, errors, skipped = summary(r"KIRIGAMI-HEADLESS: ran (\d+) failures (\d+) errors (\d+) skipped (\d+)", out)
    assert (failures, errors, skipped) == (0, 0, 0), out[-8000:]
    assert ran >= 21, out[-4000:]
    assert rc == 0, out[-4000:]


def test_gui_smoke_under_xvfb(freecad_env, require, artifacts, tmp_path):
    require("freecadcmd")                      # FreeCAD absent: skip; FreeCAD without its GUI tools: fail
    exe, xvfb = shutil.which("freecad"), shutil.which("xvfb-run")
    assert exe and xvfb, ("freecadcmd is installed but freecad or xvfb-run is not: "
                          "`bash scripts/setup.sh --freecad` installs freecad-python3, xvfb and xauth")
    folder, record_screenshot = artifacts
    shot = tmp_path / "kirigami-3dview.png"
    env = dict(freecad_env, KIRIGAMI_TEST_OUT=str(tmp_path), KIRIGAMI_SCREENSHOT=str(shot))
    rc, out = run([xvfb, "-a", "-s", "-screen 0 1280x1024x24", exe, str(HERE / "fc_gui_smoke.py")], env, timeout=900)
    ran, failures, errors = summary(r"KIRIGAMI-GUI: ran (\d+) failures (\d+) errors (\d+)", out)
    assert (failures, errors) == (0, 0), out[-8000:]
    assert ran >= 12
    assert rc == 0, out[-4000:]
    assert f"KIRIGAMI-SCREENSHOT: {shot}" in out
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    kept = folder / shot.name
    shutil.copyfile(shot, kept)                # kept for CI: build/freecad/ is the artefact folder
    record_screenshot(str(kept))
    # the main window with the Kirigami task panel, and the kirigami half-way along its fold
    for name in ("kirigami-taskpanel.png", "kirigami-fold50.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
        shutil.copyfile(tmp_path / name, folder / name)
        record_screenshot(str(folder / name))
