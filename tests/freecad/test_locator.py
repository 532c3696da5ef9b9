"""The workbench's locator (plain Python, no FreeCAD needed): which folders go in front of
FreeCAD's sys.path so that kirigami_fab and the venv's packages are found."""
import importlib.util
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture
def locator(monkeypatch):
    spec = importlib.util.spec_from_file_location("kirigami_wb_locator_under_test",
                                                  REPO / "freecad_workbench" / "kirigami_wb_locator.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    monkeypatch.delenv(module.VENV_VARIABLE, raising=False)
    return module


def version():
    return f"python{sys.version_info.major}.{sys.version_info.minor}"


def fake_venv(root: Path, python: str) -> Path:
    site = root / "lib" / python / "site-packages"
    site.mkdir(parents=True)
    return site


def test_repository_and_its_venv_by_default(locator):
    paths, notes = locator.library_paths()
    assert paths[0] == str(REPO)
    assert Path(locator.REPO_DIR) == REPO and Path(locator.WORKBENCH_DIR) == REPO / "freecad_workbench"
    venv_site = REPO / ".venv" / "lib" / version() / "site-packages"
    if venv_site.is_dir():
        assert paths[1:] == [str(venv_site)] and notes == []


def test_environment_variable_names_a_venv_or_a_site_folder(locator, monkeypatch, tmp_path):
    site = fake_venv(tmp_path / "venv", version())
    monkeypatch.setenv(locator.VENV_VARIABLE, str(tmp_path / "venv"))
    assert locator.library_paths() == ([str(REPO), str(site)], [])
    monkeypatch.setenv(locator.VENV_VARIABLE, str(site))
    assert locator.library_paths() == ([str(REPO), str(site)], [])


def test_a_venv_of_another_python_is_skipped_with_a_note(locator, monkeypatch, tmp_path):
    fake_venv(tmp_path / "venv", "python3.99")
    monkeypatch.setenv(locator.VENV_VARIABLE, str(tmp_path / "venv"))
    paths, notes = locator.library_paths()
    assert paths == [str(REPO)]
    assert len(notes) == 1 and "python3.99" in notes[0] and version() in notes[0]
    monkeypatch.setenv(locator.VENV_VARIABLE, str(tmp_path / "missing"))
    paths, notes = locator.library_paths()
    assert paths == [str(REPO)] and "does not exist" in notes[0]


def test_setup_puts_the_folders_in_front_once(locator, monkeypatch, tmp_path):
    site = fake_venv(tmp_path / "venv", version())
    monkeypatch.setenv(locator.VENV_VARIABLE, str(tmp_path / "venv"))
    monkeypatch.setattr(sys, "path", ["/usr/lib/python3/dist-packages", str(site), "/elsewhere"])
    assert locator.setup_library_path() == []
    assert sys.path == [str(REPO), str(site), "/usr/lib/python3/dist-packages", "/elsewhere"]
    locator.setup_library_path()
    assert sys.path == [str(REPO), str(site), "/usr/lib/python3/dist-packages", "/elsewhere"]


def test_icons_are_svg_files(locator):
    for name in ("KirigamiWorkbench", "Kirigami", "Unfolding", "Create", "Fold", "ExportSheets", "ExportStep"):
        text = Path(locator.icon(name)).read_text(encoding="utf-8")
        assert "<svg" in text and 'viewBox="0 0 64 64"' in text, name


def test_check_library_passes_in_the_project_venv(locator):
    assert locator.check_library() is None


def test_a_namespace_package_of_the_venv_beats_a_regular_one_further_down(locator, monkeypatch, tmp_path):
    # like Debian's mpl_toolkits/__init__.py shadowing the venv matplotlib's namespace portion
    site = fake_venv(tmp_path / "venv", version())
    (site / "kfab_nspkg" / "sub").mkdir(parents=True)
    (site / "kfab_nspkg" / "sub" / "__init__.py").write_text("ORIGIN = 'venv'\n")
    system = tmp_path / "dist-packages"
    (system / "kfab_nspkg" / "sub").mkdir(parents=True)
    (system / "kfab_nspkg" / "__init__.py").write_text("")
    (system / "kfab_nspkg" / "sub" / "__init__.py").write_text("ORIGIN = 'system'\n")
    monkeypatch.setenv(locator.VENV_VARIABLE, str(tmp_path / "venv"))
    monkeypatch.setattr(sys, "path", [str(system)] + sys.path)
    for name in ("kfab_nspkg", "kfab_nspkg.sub"):
        monkeypatch.delitem(sys.modules, name, raising=False)
    locator.setup_library_path()
    import kfab_nspkg.sub

    assert kfab_nspkg.sub.ORIGIN == "venv"
    for name in ("kfab_nspkg", "kfab_nspkg.sub"):
        sys.modules.pop(name, None)
