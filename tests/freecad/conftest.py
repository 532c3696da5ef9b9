"""Fixtures for the FreeCAD workbench tests: an isolated FreeCAD user folder with the
repository linked in as Mod/KirigamiFab, and the screenshot path in the summary."""
import os
import shutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
ARTIFACTS = REPO / "build" / "freecad"
_screenshots: list[str] = []


@pytest.fixture(scope="session")
def freecad_env(tmp_path_factory):
    """Environment for freecadcmd / freecad: FREECAD_USER_DATA with Mod/KirigamiFab -> repo."""
    root = tmp_path_factory.mktemp("freecad-user")
    (root / "Mod").mkdir()
    (root / "Mod" / "KirigamiFab").symlink_to(REPO, target_is_directory=True)
    env = dict(os.environ)
    env.update(FREECAD_USER_DATA=str(root), MPLBACKEND="Agg", QTWEBENGINE_DISABLE_SANDBOX="1",
               PYTHONDONTWRITEBYTECODE="1")
    env.pop("KIRIGAMI_FAB_VENV", None)
    env.pop("PYTHONPATH", None)
    return env


@pytest.fixture
def require():
    """require(program) -> its path, or skip the test with the reason."""
    def find(program: str) -> str:
        path = shutil.which(program)
        if path is None:
            pytest.skip(f"{program} not found: install Debian's freecad-python3, xvfb and xauth "
                        f"with `bash scripts/setup.sh --freecad`")
        return path
    return find


@pytest.fixture
def artifacts():
    """(folder for CI artefacts, a function recording a screenshot for the summary)."""
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    return ARTIFACTS, _screenshots.append


def pytest_terminal_summary(terminalreporter):
    for path in _screenshots:
        terminalreporter.write_line(f"FreeCAD screenshot: {path}")
