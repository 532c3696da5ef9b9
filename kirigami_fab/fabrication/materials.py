"""Material presets: thickness, kerf, how folds are made, laser settings, bed, labels.

Presets are TOML files (``templates/materials/NAME.toml``); a user copies one and passes
``--material PATH.toml``. :func:`load_material` validates every key and raises
:class:`~kirigami_fab.errors.MaterialError` with a one-line message naming the file and key.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path
from types import MappingProxyType

import tomllib

from ..errors import MaterialError
from .labels import available_fonts

#: folders searched for ``NAME.toml`` (the repository's templates, then a packaged copy)
PRESET_DIRS: tuple[Path, ...] = (
    Path(__file__).resolve().parents[2] / "templates" / "materials",
    Path(__file__).resolve().parents[1] / "data" / "materials",
)

FOLD_METHODS = ("perforate", "score", "membrane", "bend")
#: upper bounds of the preset keys (the messages state the valid range)
MAX_LENGTH_MM = 1000.0       # fold cuts, bridges, label heights, margins
MAX_BED_MM = 1e5
MAX_SPEED = 1e5              # mm/s
MAX_PASSES = 100
#: the preset the CLI and the workbench start from
DEFAULT_MATERIAL = "plywood1.5"
LASER_KEYS = ("engrave", "fold_mountain", "fold_valley", "hinge_slot", "cut_inner", "cut_outer")


@dataclass(frozen=True)
class LaserSetting:
    speed: float        # mm/s
    power: float        # % (maximum power)
    min_power: float    # % (LightBurn's minimum power, at corners)
    passes: int

    @property
    def feed(self) -> float:
        """G-code feed in mm/min."""
        return self.speed * 60.0


@dataclass(frozen=True)
class FoldSpec:
    method: str                       # perforate | score | membrane | bend
    cut: float = 0.0                  # perforation cut length (perforate, bend)
    bridge: float = 0.0               # perforation bridge length
    end_bridge: float = 0.0           # bridge at each end of a fold
    membrane_thickness: float = 0.0   # membrane (felt) thickness
    membrane_side: str = "auto"       # top | bottom | auto
    hinge_model: str = "arc"          # arc | pivot
    k_factor: float = 0.44            # bend
    inner_radius: float = 0.0         # bend


@dataclass(frozen=True)
class LabelSpec:
    font: str = "futural"
    height_min: float = 1.5
    height_max: float = 6.0
    clearance: float = 0.5


@dataclass(frozen=True)
class LayoutSpec:
    bed_width: float = 600.0
    bed_height: float = 400.0
    margin: float = 5.0
    spacing: float = 3.0
    glue_tabs: bool = False
    tab_height: float = 5.0


@dataclass(frozen=True)
class Material:
    name: str
    description: str
    thickness: float
    kerf: float
    kerf_compensation: str            # geometry | software
    min_feature: float
    fold: FoldSpec
    labels: LabelSpec
    layout: LayoutSpec
    laser: MappingProxyType           # laser key -> LaserSetting
    machine: str = ""
    s_max: int = 1000
    travel_speed: float = 150.0
    acceleration: float = 1000.0      # mm/s^2, GRBL $120/$121 (time estimate)
    junction_deviation: float = 0.01  # mm, GRBL $11 (time estimate: speed through corners)
    source: str = ""

    @property
    def geometric_kerf(self) -> float:
        """Kerf applied to the geometry (0 when the laser software compensates)."""
        return self.kerf if self.kerf_compensation == "geometry" else 0.0

    def setting(self, key: str) -> LaserSetting:
        return self.laser[key]

    def with_options(self, **changes) -> "Material":
        """A copy with top-level or nested options replaced, e.g. ``kerf_compensation="software"``.

        ``layout={"glue_tabs": True}``. Values are validated like a preset's.
        """
        data = self.as_dict()
        for key, value in changes.items():
            if isinstance(value, dict):
                data.setdefault(key, {}).update(value)
            else:
                data["material"][key] = value
        return material_from_dict(data, self.source)

    def as_dict(self) -> dict:
        """The preset as TOML-shaped data (inverse of :func:`material_from_dict`)."""
        return {
            "material": {"name": self.name, "description": self.description, "thickness": self.thickness,
                         "kerf": self.kerf, "kerf_compensation": self.kerf_compensation,
                         "min_feature": self.min_feature},
            "fold": {k: v for k, v in asdict(self.fold).items() if k in _FOLD_KEYS[self.fold.method] or k == "method"},
            "labels": asdict(self.labels),
            "layout": asdict(self.layout),
            "laser": {"machine": self.machine, "s_max": self.s_max, "travel_speed": self.travel_speed,
                      "acceleration": self.acceleration, "junction_deviation": self.junction_deviation,
                      **{k: asdict(v) for k, v in self.laser.items()}},
        }


_FOLD_KEYS = {
    "perforate": {"cut", "bridge", "end_bridge"},
    "score": set(),
    "membrane": {"membrane_thickness", "membrane_side", "hinge_model"},
    "bend": {"cut", "bridge", "end_bridge", "k_factor", "inner_radius"},
}


def list_materials() -> list[str]:
    """Names of the built-in presets."""
    names = set()
    for folder in PRESET_DIRS:
        if folder.is_dir():
            names.update(p.stem for p in folder.glob("*.toml"))
    return sorted(names)


def find_material(name_or_path) -> Path:
    text = str(name_or_path)
    path = Path(text)
    if text.endswith(".toml") or path.is_file():
        if not path.is_file():
            raise MaterialError(f"material file {text} does not exist")
        return path
    for folder in PRESET_DIRS:
        candidate = folder / f"{text}.toml"
        if candidate.is_file():
            return candidate
    known = ", ".join(list_materials()) or "none found"
    raise MaterialError(f"unknown material {text!r} (built-in presets: {known}; or give a PATH.toml)")


def load_material(name_or_path) -> Material:
    """Load and validate a preset by name (``plywood1.5``) or path (``my.toml``)."""
    if isinstance(name_or_path, Material):
        return name_or_path
    path = find_material(name_or_path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise MaterialError(f"{path}: not valid TOML ({exc})") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise MaterialError(f"{path}: cannot read ({exc})") from None
    return material_from_dict(data, str(path))


class _Reader:
    """Typed access to one TOML table that remembers which keys were used."""

    def __init__(self, data, where: str, source: str):
        if not isinstance(data, dict):
            raise MaterialError(f"{source}: [{where}] must be a table")
        self.data, self.where, self.source, self.used = data, where, source, set()

    def _key(self, key):
        return f"{self.where}.{key}"

    def get(self, key, kind, default=None, required=False):
        self.used.add(key)
        if key not in self.data:
            if required:
                raise MaterialError(f"{self.source}: missing key {self._key(key)}")
            return default
        value = self.data[key]
        if kind is float:
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise MaterialError(f"{self.source}: {self._key(key)} must be a number, got {value!r}")
            return float(value)
        if kind is int:
            if isinstance(value, bool) or not isinstance(value, int):
                raise MaterialError(f"{self.source}: {self._key(key)} must be an integer, got {value!r}")
            return value
        if not isinstance(value, kind):
            raise MaterialError(f"{self.source}: {self._key(key)} must be a {kind.__name__}, got {value!r}")
        return value

    def number(self, key, default=None, *, required=False, low=0.0, strict=True, high=math.inf):
        value = self.get(key, float, default, required)
        if value is None:
            return value
        if (value <= low if strict else value < low) or value > high:
            bound = f"> {low:g}" if strict else f">= {low:g}"
            if high < math.inf:
                bound += f" and <= {high:g}"
            raise MaterialError(f"{self.source}: {self._key(key)} must be {bound}, got {value:g}")
        return value

    def choice(self, key, options, default=None, required=False):
        value = self.get(key, str, default, required)
        if value not in options:
            raise MaterialError(f"{self.source}: {self._key(key)} must be one of {', '.join(options)}, got {value!r}")
        return value

    def table(self, key, required=True):
        self.used.add(key)
        if key not in self.data:
            if required:
                raise MaterialError(f"{self.source}: missing table [{self._key(key)}]")
            return _Reader({}, self._key(key), self.source)
        return _Reader(self.data[key], self._key(key) if self.where else key, self.source)

    def finish(self, allowed=None):
        unknown = sorted(set(self.data) - (self.used if allowed is None else set(allowed) | self.used))
        if unknown:
            raise MaterialError(f"{self.source}: unknown key {self._key(unknown[0])}")


def material_from_dict(data: dict, source: str = "<material>") -> Material:
    """Validate TOML-shaped data into a :class:`Material` (see templates/materials/*.toml)."""
    root = _Reader(data, "", source)
    root._key = lambda key: key  # top level has no prefix
    m = root.table("material")
    name = m.get("name", str, required=True)
    description = m.get("description", str, "")
    thickness = m.number("thickness", required=True, high=50.0)
    kerf = m.number("kerf", required=True, low=0.0, strict=False, high=5.0)
    kerf_mode = m.choice("kerf_compensation", ("geometry", "software"), "geometry")
    min_feature = m.number("min_feature", 0.5, high=MAX_LENGTH_MM)
    m.finish()

    f = root.table("fold")
    method = f.choice("method", FOLD_METHODS, required=True)
    allowed = _FOLD_KEYS[method] | {"method"}
    fold_args = {"method": method}
    if method in ("perforate", "bend"):
        fold_args["cut"] = f.number("cut", required=True, high=MAX_LENGTH_MM)
        fold_args["bridge"] = f.number("bridge", required=True, high=MAX_LENGTH_MM)
        fold_args["end_bridge"] = f.number("end_bridge", fold_args["bridge"], high=MAX_LENGTH_MM)
    if method == "membrane":
        fold_args["membrane_thickness"] = f.number("membrane_thickness", 0.0, low=0.0, strict=False, high=50.0)
        fold_args["membrane_side"] = f.choice("membrane_side", ("top", "bottom", "auto"), "auto")
        fold_args["hinge_model"] = f.choice("hinge_model", ("arc", "pivot"), "arc")
    if method == "bend":
        fold_args["k_factor"] = f.number("k_factor", 0.44, low=0.0, strict=False, high=1.0)
        fold_args["inner_radius"] = f.number("inner_radius", thickness, low=0.0, strict=False, high=MAX_LENGTH_MM)
    unknown = sorted(set(f.data) - allowed)
    if unknown:
        raise MaterialError(f"{source}: key fold.{unknown[0]} is unknown or does not apply to fold.method = {method!r}")
    fold = FoldSpec(**fold_args)

    lab = root.table("labels", required=False)
    labels = LabelSpec(font=lab.get("font", str, "futural"), height_min=lab.number("height_min", 1.5, high=MAX_LENGTH_MM),
                       height_max=lab.number("height_max", 6.0, high=MAX_LENGTH_MM),
                       clearance=lab.number("clearance", 0.5, strict=False, high=MAX_LENGTH_MM))
    if labels.height_max < labels.height_min:
        raise MaterialError(f"{source}: labels.height_max ({labels.height_max:g}) is below labels.height_min ({labels.height_min:g})")
    if labels.font not in available_fonts():
        raise MaterialError(f"{source}: labels.font {labels.font!r} is not a Hershey font (try futural, rowmans, timesr)")
    lab.finish()

    lay = root.table("layout", required=False)
    layout = LayoutSpec(bed_width=lay.number("bed_width", 600.0, high=MAX_BED_MM),
                        bed_height=lay.number("bed_height", 400.0, high=MAX_BED_MM),
                        margin=lay.number("margin", 5.0, strict=False, high=MAX_LENGTH_MM),
                        spacing=lay.number("spacing", 3.0, strict=False, high=MAX_LENGTH_MM),
                        glue_tabs=lay.get("glue_tabs", bool, False), tab_height=lay.number("tab_height", 5.0, high=100.0))
    if min(layout.bed_width, layout.bed_height) <= 2 * layout.margin + 20:
        raise MaterialError(f"{source}: layout.bed_width/bed_height leave no room inside layout.margin")
    lay.finish()

    las = root.table("laser")
    machine = las.get("machine", str, "")
    s_max = las.get("s_max", int, 1000)
    if not 1 <= s_max <= 1_000_000:
        raise MaterialError(f"{source}: laser.s_max must be from 1 to 1000000, got {s_max}")
    travel = las.number("travel_speed", 150.0, high=MAX_SPEED)
    acceleration = las.number("acceleration", 1000.0, high=1e6)
    junction_deviation = las.number("junction_deviation", 0.01, high=1.0)
    settings = {}
    for key in LASER_KEYS:
        t = las.table(key)
        power = t.number("power", required=True, high=100.0)
        settings[key] = LaserSetting(speed=t.number("speed", required=True, high=MAX_SPEED), power=power,
                                     min_power=t.number("min_power", min(power, 10.0), low=0.0, strict=False, high=power),
                                     passes=t.get("passes", int, 1))
        if not 1 <= settings[key].passes <= MAX_PASSES:
            raise MaterialError(f"{source}: laser.{key}.passes must be from 1 to {MAX_PASSES}, got {settings[key].passes}")
        t.finish()
    las.finish()
    root.finish()
    return Material(name=name, description=description, thickness=thickness, kerf=kerf, kerf_compensation=kerf_mode,
                    min_feature=min_feature, fold=fold, labels=labels, layout=layout,
                    laser=MappingProxyType(settings), machine=machine, s_max=s_max, travel_speed=travel, acceleration=acceleration,
                    junction_deviation=junction_deviation, source=source)
