"""The one table mapping a fabrication operation to every writer's notion of it.

Each writer (DXF layer and ACI colour, SVG stroke, LightBurn cut index, G-code order) reads this
table and nothing else, so a layer cannot drift between formats. ``order`` is the cutting order:
engraving first, folds, hinge slots, inner cuts, outer cuts last (a part must not move before its
holes are cut). REFERENCE (the 100 mm bar and its text) is never sent to the laser.
"""
from __future__ import annotations

import enum
from dataclasses import dataclass


@dataclass(frozen=True)
class OperationStyle:
    layer: str               # DXF layer name, SVG group suffix
    aci: int                 # DXF AutoCAD colour index
    rgb: tuple[int, int, int]
    lightburn_index: int     # CutSetting index (30 = LightBurn tool layer T1, not output)
    order: int               # cutting order, low first
    laser_key: str | None    # key of the material's [laser] table; None: not output
    kerf_offset: bool        # geometry on this layer is kerf-compensated (offset by kerf/2)
    closed: bool             # paths are closed loops


class Operation(enum.Enum):
    ENGRAVE = "ENGRAVE_LABEL"
    FOLD_MOUNTAIN = "FOLD_MOUNTAIN"
    FOLD_VALLEY = "FOLD_VALLEY"
    HINGE_SLOT = "HINGE_SLOT"
    CUT_INNER = "CUT_INNER"
    CUT_OUTER = "CUT_OUTER"
    REFERENCE = "REFERENCE"

    @property
    def style(self) -> OperationStyle:
        return OPERATIONS[self]

    @property
    def output(self) -> bool:
        return OPERATIONS[self].laser_key is not None


OPERATIONS: dict[Operation, OperationStyle] = {
    Operation.ENGRAVE: OperationStyle("ENGRAVE_LABEL", 3, (0, 160, 0), 0, 0, "engrave", False, False),
    Operation.FOLD_MOUNTAIN: OperationStyle("FOLD_MOUNTAIN", 6, (255, 0, 255), 1, 1, "fold_mountain", False, False),
    Operation.FOLD_VALLEY: OperationStyle("FOLD_VALLEY", 4, (0, 190, 255), 2, 2, "fold_valley", False, False),
    Operation.HINGE_SLOT: OperationStyle("HINGE_SLOT", 2, (230, 180, 0), 3, 3, "hinge_slot", False, False),
    Operation.CUT_INNER: OperationStyle("CUT_INNER", 5, (0, 0, 255), 4, 4, "cut_inner", True, True),
    Operation.CUT_OUTER: OperationStyle("CUT_OUTER", 1, (255, 0, 0), 5, 5, "cut_outer", True, True),
    Operation.REFERENCE: OperationStyle("REFERENCE", 7, (0, 0, 0), 30, 6, None, False, False),
}

#: operations in cutting order
CUT_ORDER: tuple[Operation, ...] = tuple(sorted(OPERATIONS, key=lambda op: OPERATIONS[op].order))
#: operations sent to the laser, in cutting order
OUTPUT_ORDER: tuple[Operation, ...] = tuple(op for op in CUT_ORDER if op.output)
#: operations that cut through the sheet
THROUGH_CUTS: frozenset[Operation] = frozenset({Operation.CUT_INNER, Operation.CUT_OUTER, Operation.HINGE_SLOT})


def hex_colour(op: Operation) -> str:
    r, g, b = OPERATIONS[op].rgb
    return f"#{r:02x}{g:02x}{b:02x}"
