import pytest

from kirigami_fab.errors import MaterialError
from kirigami_fab.fabrication.materials import LASER_KEYS, list_materials, load_material, material_from_dict

PRESETS = ["paper300gsm", "paper160gsm", "cardboard1", "polypropylene0.5", "plywood1.5", "plywood3", "steel0.5"]


def test_all_presets_listed_and_valid():
    assert set(PRESETS) <= set(list_materials())
    for name in PRESETS:
        m = load_material(name)
        assert m.name == name
        assert m.thickness > 0 and m.kerf > 0
        assert set(m.laser) == set(LASER_KEYS)
        assert m.layout.bed_width > 100 and m.labels.height_min <= m.labels.height_max


def test_preset_methods():
    assert load_material("plywood1.5").fold.method == "membrane"
    assert load_material("plywood1.5").fold.membrane_thickness > 0
    assert load_material("steel0.5").fold.method == "bend"
    assert load_material("paper300gsm").fold.cut == 1.5


def test_round_trip_and_path(tmp_path):
    m = load_material("plywood1.5")
    assert material_from_dict(m.as_dict(), "x") == m.__class__(**{**m.__dict__, "source": "x"})
    src = (load_material("paper300gsm").source)
    path = tmp_path / "mine.toml"
    path.write_text(open(src).read().replace('name = "paper300gsm"', 'name = "mine"'))
    assert load_material(str(path)).name == "mine"


def test_with_options_validates():
    m = load_material("paper300gsm").with_options(kerf_compensation="software", layout={"bed_width": 300.0})
    assert m.geometric_kerf == 0 and m.layout.bed_width == 300
    with pytest.raises(MaterialError, match="material.kerf_compensation"):
        load_material("paper300gsm").with_options(kerf_compensation="laser")


def _preset_text():
    return open(load_material("paper300gsm").source).read()


@pytest.mark.parametrize("old,new,key", [
    ("kerf = 0.08", "kerf = -0.1", "material.kerf"),
    ("kerf = 0.08", "kerf = \"thin\"", "material.kerf"),
    ("kerf = 0.08\n", "", "material.kerf"),
    ("thickness = 0.4", "thickness = 0.4\nthicknes = 1", "material.thicknes"),
    ('method = "perforate"', 'method = "glue"', "fold.method"),
    ("cut = 1.5 ", "cutt = 1.5 ", "fold.cut"),
    ('method = "perforate"', 'method = "membrane"', "fold.bridge"),
    ('font = "futural"', 'font = "arial"', "labels.font"),
    ("height_max = 5.0", "height_max = 0.5", "labels.height_max"),
    ("passes = 1 }\nfold_valley", "passes = 0 }\nfold_valley", "laser.fold_mountain.passes"),
    ("power = 14.0, min_power = 5.0, passes = 1 }\nhinge_slot", "power = 140.0, min_power = 5.0, passes = 1 }\nhinge_slot",
     "laser.fold_valley.power"),
    ("glue_tabs = true", "glue_tabs = 1", "layout.glue_tabs"),
    ("[laser]", "[laserr]", "laser"),
])
def test_bad_presets_name_the_key(tmp_path, old, new, key):
    text = _preset_text()
    assert old in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(MaterialError) as info:
        load_material(str(path))
    message = str(info.value)
    assert key in message and "\n" not in message and str(path) in message


def test_bad_toml_and_missing(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("[material\nname=")
    with pytest.raises(MaterialError, match="not valid TOML"):
        load_material(str(path))
    with pytest.raises(MaterialError, match="unknown material 'balsa'"):
        load_material("balsa")
    with pytest.raises(MaterialError, match="does not exist"):
        load_material(str(tmp_path / "none.toml"))
