"""A strict reader of the G-code subset GRBL 1.1 accepts, written from GRBL's documentation
(grbl/grbl wiki "Grbl v1.1 Commands", doc/markdown/laser_mode.md, the error codes of
doc/csv/error_codes_en_US.csv). It does not share code with the writer.

``check(text, s_max)`` parses every line as GRBL's g-code parser would and raises
:class:`GrblError` naming the line and GRBL's error for anything GRBL would reject; it returns the
motion it ran: cut and travel lengths, per laser section (``; --- LAYER:`` comments), extents.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

LINE_BUFFER = 80                     # GRBL's LINE_BUFFER_SIZE: at most 79 characters per block
NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)")
MODAL_GROUPS = {                     # the G and M words GRBL 1.1 supports, by modal group
    "G0": "motion", "G1": "motion", "G2": "motion", "G3": "motion", "G38.2": "motion", "G80": "motion",
    "G17": "plane", "G18": "plane", "G19": "plane", "G90": "distance", "G91": "distance",
    "G93": "feedmode", "G94": "feedmode", "G20": "units", "G21": "units", "G54": "wcs", "G4": "nonmodal",
    "G28": "nonmodal", "G30": "nonmodal", "G92": "nonmodal", "G10": "nonmodal", "G53": "nonmodal",
    "M0": "stopping", "M1": "stopping", "M2": "stopping", "M30": "stopping",
    "M3": "spindle", "M4": "spindle", "M5": "spindle", "M7": "coolant", "M8": "coolant", "M9": "coolant",
}
VALUE_WORDS = set("FIJKLNPRSTXYZ")


class GrblError(ValueError):
    pass


@dataclass
class Run:
    cut_mm: float = 0.0
    travel_mm: float = 0.0
    cut_by_section: dict = field(default_factory=dict)
    lit_points: list = field(default_factory=list)
    max_feed: float = 0.0
    max_s: float = 0.0
    sections: list = field(default_factory=list)
    runs: list = field(default_factory=list)          # (section, [(x, y), ...], ended) of each lit run
    settings_comment: str = ""


def _strip(line: str) -> str:
    out, depth = [], 0
    for ch in line:
        if ch == ";" and depth == 0:
            break
        if ch == "(":
            if depth:
                raise GrblError("nested comment")
            depth = 1
            continue
        if ch == ")" and depth:
            depth = 0
            continue
        if not depth and not ch.isspace():
            out.append(ch.upper())
    if depth:
        raise GrblError("unclosed comment")
    return "".join(out)


def check(text: str, s_max: int) -> Run:
    run = Run()
    units = distance = None
    motion, feed, spindle, s_value = None, None, "M5", 0.0
    x = y = 0.0
    section = None
    for number, raw in enumerate(text.splitlines(), 1):
        where = f"line {number}: {raw!r}"
        if raw.lstrip().startswith("; ---"):
            section = raw.split("---", 1)[1].split(":", 1)[0].strip()
            run.sections.append(section)
        elif raw.startswith(";"):
            run.settings_comment += raw + "\n"
        block = _strip(raw)
        if not block:
            continue
        if len(block) >= LINE_BUFFER:
            raise GrblError(f"{where}: error 11 line overflow")
        if block.startswith("$"):
            raise GrblError(f"{where}: a $ setting in a job file")
        pos, words = 0, []
        while pos < len(block):
            letter = block[pos]
            if not letter.isalpha():
                raise GrblError(f"{where}: error 1 expected command letter")
            m = NUMBER.match(block, pos + 1)
            if not m:
                raise GrblError(f"{where}: error 2 bad number format")
            words.append((letter, m.group(0)))
            pos = m.end()
        groups, letters, new = set(), set(), {}
        for letter, value in words:
            if letter in "GM":
                code = f"{letter}{float(value):g}"
                if code not in MODAL_GROUPS:
                    raise GrblError(f"{where}: error 20 unsupported command {code}")
                group = MODAL_GROUPS[code]
                if group in groups:
                    raise GrblError(f"{where}: error 21 modal group violation ({group})")
                groups.add(group)
                new[group] = code
            elif letter in VALUE_WORDS:
                if letter in letters:
                    raise GrblError(f"{where}: error 25 repeated {letter} word")
                letters.add(letter)
                new[letter] = float(value)
            else:
                raise GrblError(f"{where}: error 20 unsupported word {letter}")
        if "units" in new:
            units = new["units"]
        if "distance" in new:
            distance = new["distance"]
        if "spindle" in new:
            spindle = new["spindle"]
        if "S" in new:
            if new["S"] < 0:
                raise GrblError(f"{where}: error 4 negative S")
            s_value = new["S"]
            run.max_s = max(run.max_s, s_value)
        if "F" in new:
            if new["F"] <= 0:
                raise GrblError(f"{where}: error 4 non-positive feed")
            feed = new["F"]
            run.max_feed = max(run.max_feed, feed)
        if "motion" in new:
            motion = new["motion"]
        if "stopping" in new:
            motion = None
        axes = {k for k in ("X", "Y", "Z") if k in new}
        if axes:
            if motion not in ("G0", "G1"):
                raise GrblError(f"{where}: axis words without G0/G1 (this job uses no arcs)")
            if units != "G21" or distance != "G90":
                raise GrblError(f"{where}: motion before G21 (mm) and G90 (absolute)")
            if motion == "G1" and feed is None:
                raise GrblError(f"{where}: error 22 feed rate has not yet been set")
            nx, ny = new.get("X", x), new.get("Y", y)
            step = math.hypot(nx - x, ny - y)
            lit = motion == "G1" and spindle in ("M3", "M4") and s_value > 0
            if lit:
                if not run.runs or run.runs[-1][2]:
                    run.runs.append((section, [(x, y)], False))
                run.runs[-1][1].append((nx, ny))
                run.cut_mm += step
                run.cut_by_section[section] = run.cut_by_section.get(section, 0.0) + step
                run.lit_points += [(x, y), (nx, ny)]
            else:
                if run.runs and not run.runs[-1][2]:
                    run.runs[-1] = (run.runs[-1][0], run.runs[-1][1], True)
                if motion == "G0" and s_value > 0 and spindle != "M5":
                    raise GrblError(f"{where}: G0 with the laser armed (S>0)")
                run.travel_mm += step
            x, y = nx, ny
        elif motion in ("G0", "G1") and "motion" in new:
            raise GrblError(f"{where}: error 26 G0/G1 without axis words")
    if run.max_s > s_max:
        raise GrblError(f"S{run.max_s:g} exceeds $30={s_max}")
    if spindle != "M5":
        raise GrblError("the job ends with the laser on (no M5)")
    return run
