"""The one table mapping a fabrication operation to every writer's notion of it.

Colours are LightBurn's: each operation is drawn on one LightBurn layer (its ``lightburn_index``,
C00..C29, or a tool layer T1/T2) and in that layer's palette colour in every format: the DXF layer
and entities carry it as true colour plus the nearest AutoCAD colour index (R12 has only the
index), the SVG stroke is its hex code, and the .lbrn2 CutSetting has that index. A file imported
into LightBurn therefore lands each operation on the layer it has in our own .lbrn2, and red means
the same thing in every file. The reference bar is on tool layer T1 (index 30), which LightBurn
never sends to the laser; its DXF layer is also non-plotting.

``order`` is the cutting order: engraving first, folds, hinge slots, inner cuts, outer cuts last (a
part must not move before its holes are cut). The table for the README: :func:`colour_table_markdown`.
"""
from __future__ import annotations

import enum
import functools
from dataclasses import dataclass

#: LightBurn's layer palette, index -> RGB (LightBurn 2.0 documentation, Reference > UI > Color
#: Palette, "RGB and hex codes", as transcribed in boxes.py's LightBurnColor table); 30 and 31 are
#: the tool layers T1 and T2, never output
LIGHTBURN_PALETTE: dict[int, tuple[int, int, int]] = {
    0: (0x00, 0x00, 0x00), 1: (0x00, 0x00, 0xFF), 2: (0xFF, 0x00, 0x00), 3: (0x00, 0xE0, 0x00),
    4: (0xD0, 0xD0, 0x00), 5: (0xFF, 0x80, 0x00), 6: (0x00, 0xE0, 0xE0), 7: (0xFF, 0x00, 0xFF),
    8: (0xB4, 0xB4, 0xB4), 9: (0x00, 0x00, 0xA0), 10: (0xA0, 0x00, 0x00), 11: (0x00, 0xA0, 0x00),
    12: (0xA0, 0xA0, 0x00), 13: (0xC0, 0x80, 0x00), 14: (0x00, 0xA0, 0xFF), 15: (0xA0, 0x00, 0xA0),
    16: (0x80, 0x80, 0x80), 17: (0x7D, 0x87, 0xB9), 18: (0xBB, 0x77, 0x84), 19: (0x4A, 0x6F, 0xE3),
    20: (0xD3, 0x3F, 0x6A), 21: (0x8C, 0xD7, 0x8C), 22: (0xF0, 0xB9, 0x8D), 23: (0xF6, 0xC4, 0xE1),
    24: (0xFA, 0x9E, 0xD4), 25: (0x50, 0x0A, 0x78), 26: (0xB4, 0x5A, 0x00), 27: (0x00, 0x47, 0x54),
    28: (0x86, 0xFA, 0x88), 29: (0xFF, 0xDB, 0x66), 30: (0xF3, 0x69, 0x26), 31: (0x0C, 0x96, 0xD9),
}
#: LightBurn's tool layers (no output): index -> name
LIGHTBURN_TOOL_LAYERS: dict[int, str] = {30: "T1", 31: "T2"}


def lightburn_layer_name(index: int) -> str:
    """LightBurn's own name of a layer: ``C05``, or ``T1`` for a tool layer."""
    return LIGHTBURN_TOOL_LAYERS.get(index, f"C{index:02d}")


@functools.lru_cache(maxsize=None)
def nearest_aci(rgb: tuple[int, int, int]) -> int:
    """The AutoCAD colour index (1..255, not 7: black or white by background) nearest to ``rgb``."""
    from ezdxf.colors import aci2rgb       # ezdxf takes most of a second to import: only for DXF
    return min((sum((a - b) ** 2 for a, b in zip(aci2rgb(i), rgb, strict=False)), i) for i in range(1, 256) if i != 7)[1]


@dataclass(frozen=True)
class OperationStyle:
    layer: str               # DXF layer name, SVG group suffix
    lightburn_index: int     # LightBurn layer (0..29 output layers, 30 = tool layer T1)
    order: int               # cutting order, low first
    laser_key: str | None    # key of the material's [laser] table; None: not output
    kerf_offset: bool        # closed paths on this layer are kerf-compensated (offset by kerf/2)
    closed: bool             # paths are closed loops

    @property
    def rgb(self) -> tuple[int, int, int]:
        """The LightBurn palette colour of the layer, used by every format."""
        return LIGHTBURN_PALETTE[self.lightburn_index]

    @property
    def hex(self) -> str:
        return "#{:02x}{:02x}{:02x}".format(*self.rgb)

    @property
    def aci(self) -> int:
        """Nearest AutoCAD colour index (DXF R12, and viewers that ignore true colour)."""
        return nearest_aci(self.rgb)

    @property
    def true_color(self) -> int:
        """DXF group code 420 value 0xRRGGBB."""
        r, g, b = self.rgb
        return (r << 16) | (g << 8) | b

    @property
    def lightburn_name(self) -> str:
        return lightburn_layer_name(self.lightburn_index)

    @property
    def tool_layer(self) -> bool:
        return self.lightburn_index in LIGHTBURN_TOOL_LAYERS


class Operation(enum.Enum):
    ENGRAVE = "ENGRAVE_LABEL"
    FOLD_MOUNTAIN = "FOLD_MOUNTAIN"
    FOLD_VALLEY = "FOLD_VALLEY"
    HINGE_SLOT = "HINGE_SLOT"
    CUT_INNER = "CUT_INNER"
    CUT_OUTER = "CUT_OUTER"
    REFERENCE = "T1_REFERENCE_NO_OUTPUT"

    @property
    def style(self) -> OperationStyle:
        return OPERATIONS[self]

    @property
    def output(self) -> bool:
        return OPERATIONS[self].laser_key is not None


OPERATIONS: dict[Operation, OperationStyle] = {
    Operation.ENGRAVE: OperationStyle("ENGRAVE_LABEL", 3, 0, "engrave", False, False),             # C03 green
    Operation.FOLD_MOUNTAIN: OperationStyle("FOLD_MOUNTAIN", 7, 1, "fold_mountain", False, False),  # C07 magenta
    Operation.FOLD_VALLEY: OperationStyle("FOLD_VALLEY", 6, 2, "fold_valley", False, False),        # C06 cyan
    Operation.HINGE_SLOT: OperationStyle("HINGE_SLOT", 4, 3, "hinge_slot", False, False),           # C04 yellow-olive
    Operation.CUT_INNER: OperationStyle("CUT_INNER", 1, 4, "cut_inner", True, True),                # C01 blue
    Operation.CUT_OUTER: OperationStyle("CUT_OUTER", 2, 5, "cut_outer", True, True),                # C02 red
    Operation.REFERENCE: OperationStyle("T1_REFERENCE_NO_OUTPUT", 30, 6, None, False, False),       # T1 tool layer
}

#: operations in cutting order
CUT_ORDER: tuple[Operation, ...] = tuple(sorted(OPERATIONS, key=lambda op: OPERATIONS[op].order))
#: operations sent to the laser, in cutting order
OUTPUT_ORDER: tuple[Operation, ...] = tuple(op for op in CUT_ORDER if op.output)
#: operations that cut through the sheet
THROUGH_CUTS: frozenset[Operation] = frozenset({Operation.CUT_INNER, Operation.CUT_OUTER, Operation.HINGE_SLOT})


def hex_colour(op: Operation) -> str:
    return OPERATIONS[op].hex


_DESCRIPTIONS = {
    Operation.ENGRAVE: "engraved labels (part and joint names)",
    Operation.FOLD_MOUNTAIN: "mountain folds (perforation / score)",
    Operation.FOLD_VALLEY: "valley folds (perforation / score)",
    Operation.HINGE_SLOT: "hinge slots and single-line hinge cuts",
    Operation.CUT_INNER: "inner cuts (holes), kerf-compensated",
    Operation.CUT_OUTER: "outer cuts (part outlines), kerf-compensated",
    Operation.REFERENCE: "100 mm reference bar and its text: tool layer, never output",
}


def colour_table_markdown() -> str:
    """Operation -> LightBurn layer -> colour in DXF, SVG and .lbrn2, as a Markdown table."""
    rows = ["| operation | layer name (DXF, SVG) | LightBurn layer | palette colour | DXF true colour / ACI | "
            "SVG stroke | .lbrn2 CutSetting | order |",
            "|---|---|---|---|---|---|---|---|"]
    for op in CUT_ORDER:
        s = OPERATIONS[op]
        kind = "Tool (never output)" if s.tool_layer else "Cut"
        rows.append(f"| {_DESCRIPTIONS[op]} | `{s.layer}` | {s.lightburn_name} (index {s.lightburn_index}) | "
                    f"`{s.hex.upper()}` | `{s.hex.upper()}` / {s.aci}{' (not plotted)' if not op.output else ''} | "
                    f"`{s.hex}` | index {s.lightburn_index}, {kind} | {s.order} |")
    return "\n".join(rows) + "\n"
