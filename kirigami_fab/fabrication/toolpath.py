"""The laser's tool path for one sheet, and how long a GRBL machine takes to run it.

:func:`toolpaths` is what the G-code writer emits and what the time estimate measures: every
output path in cutting order, closed loops repeated back to their start. With
``kerf_compensation = "software"`` the files meant for laser software (DXF, SVG, .lbrn2) keep the
drawn geometry and the .lbrn2 asks LightBurn to offset it, but G-code is run as it is, so here
the closed cut loops are offset by kerf/2 (outlines outward, holes inward: the same offsets the
geometry mode draws; :mod:`kirigami_fab.fabrication.kerf`).

:func:`motion_time` plans the job as GRBL 1.1's planner does: the G0 and G1 moves as one chain,
trapezoidal speed profiles with the machine's acceleration, junction speeds from GRBL's
junction-deviation rule (at most the slower move's speed), a look-ahead of 15 blocks, at rest
only at the start and the end. :func:`constant_speed_time` ignores acceleration: a lower bound.
"""
from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np
import shapely

from .kerf import QUAD_SEGS
from .operations import OUTPUT_ORDER, Operation


@dataclass(frozen=True, eq=False)
class ToolPath:
    op: Operation
    points: np.ndarray       # (k, 2) mm, closed loops end on their first point
    passes: int
    feed: float              # mm/s
    compensated: bool        # offset by kerf/2 here (software kerf mode)


def _offset_loop(points: np.ndarray, op: Operation, kerf: float) -> np.ndarray | None:
    poly = shapely.Polygon(points)
    if not poly.is_valid:
        poly = shapely.make_valid(poly)
    distance = kerf / 2 if op is Operation.CUT_OUTER else -kerf / 2
    grown = shapely.buffer(poly, distance, quad_segs=QUAD_SEGS, join_style="round")
    if grown.is_empty or grown.geom_type != "Polygon":
        return None           # a hole narrower than the kerf, or a loop split by the offset: cut as drawn
    ring = np.asarray(grown.exterior.coords)
    # start where the drawn loop starts (the closest vertex), so the run order stays the same
    start = int(np.argmin(np.linalg.norm(ring[:-1] - points[0], axis=1)))
    return np.vstack([ring[start:-1], ring[:start + 1]])


#: sheet -> its tool paths (sheets are immutable; the G-code writer and the job estimate both ask)
_SHEET_PATHS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def toolpaths(sheet) -> list[ToolPath]:
    """Every output path of ``sheet`` in cutting order (see the module docstring)."""
    cached = _SHEET_PATHS.get(sheet)
    if cached is None:
        cached = _SHEET_PATHS[sheet] = tuple(_toolpaths(sheet))
    return list(cached)


#: sheet -> (seconds with acceleration, seconds at constant speed) of its tool paths
_SHEET_TIMES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def sheet_times(sheet) -> tuple[float, float]:
    """:func:`motion_time` and :func:`constant_speed_time` of the sheet's :func:`toolpaths`, planned once.

    The G-code header and the job estimate both print them; the plan is a Python pass over every move.
    """
    cached = _SHEET_TIMES.get(sheet)
    if cached is None:
        m, paths = sheet.material, toolpaths(sheet)
        cached = _SHEET_TIMES[sheet] = (motion_time(paths, m.travel_speed, m.acceleration, m.junction_deviation),
                                        constant_speed_time(paths, m.travel_speed))
    return cached


def _toolpaths(sheet) -> list[ToolPath]:
    m = sheet.material
    software = m.kerf_compensation == "software" and m.kerf > 0
    out = []
    for op in OUTPUT_ORDER:
        s = m.setting(op.style.laser_key)
        for item in sheet.by_op(op):
            pts = np.asarray(item.points, dtype=float)
            compensated = False
            if software and item.closed and op.style.kerf_offset and len(pts) >= 3:
                off = _offset_loop(pts, op, m.kerf)
                if off is not None:
                    pts, compensated = off, True
            if item.closed and not compensated:
                pts = np.vstack([pts, pts[:1]])
            out.append(ToolPath(op, pts, s.passes, s.speed, compensated))
    return out


#: GRBL 1.1 plans this many blocks ahead (BLOCK_BUFFER_SIZE 16, one of them in execution)
PLANNER_BLOCKS = 15


def _plan(points: np.ndarray, nominal: np.ndarray, accel: float, deviation: float):
    """GRBL's planner over a chain of straight moves from rest to rest.

    ``points`` (n+1, 2), ``nominal`` (n,) the speed each move is asked for (mm/s). Returns the
    speed at every vertex (n'+1,), the move lengths (n',) and nominal speeds (n',) with zero-length
    moves dropped. A junction's speed is GRBL's junction-deviation limit, at most the slower of
    its two moves; no block may be entered faster than it can stop within the planner's look-ahead
    (GRBL assumes the last planned block ends at rest).
    """
    d = np.diff(points, axis=0)
    length = np.linalg.norm(d, axis=1)
    keep = length > 1e-9
    d, length, nominal = d[keep], length[keep], np.asarray(nominal, dtype=float)[keep]
    n = len(length)
    v = np.zeros(n + 1)
    if n == 0:
        return v, length, nominal
    u = d / length[:, None]
    cos_theta = np.clip(-(u[:-1] * u[1:]).sum(axis=1), -1.0, 1.0)   # 1: reversal, -1: straight on
    sin_half = np.sqrt(np.maximum(0.5 * (1.0 - cos_theta), 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        vj = np.sqrt(accel * deviation * sin_half / (1.0 - sin_half))
    vj = np.where(sin_half > 1 - 1e-9, np.inf, np.nan_to_num(vj, nan=0.0))
    v[1:-1] = np.minimum(vj, np.minimum(nominal[:-1], nominal[1:]))
    # look-ahead: from each vertex at most PLANNER_BLOCKS moves are planned, the last one to rest
    csum = np.concatenate([[0.0], np.cumsum(length)])
    ahead = csum[np.minimum(np.arange(n + 1) + PLANNER_BLOCKS, n)] - csum
    v = np.minimum(v, np.sqrt(2 * accel * ahead))
    # the two sweeps are sequential: Python floats (sqrt is correctly rounded in both math and
    # numpy, so the speeds are the same as with numpy scalars, several times faster)
    speeds, reach = v.tolist(), (2 * accel * length).tolist()
    for i in range(n):                       # forward: what acceleration allows
        speeds[i + 1] = min(speeds[i + 1], math.sqrt(speeds[i] ** 2 + reach[i]))
    for i in range(n - 1, -1, -1):           # backward: what deceleration allows
        speeds[i] = min(speeds[i], math.sqrt(speeds[i + 1] ** 2 + reach[i]))
    return np.array(speeds), length, nominal


def _trapezoid_time(length: np.ndarray, v0: np.ndarray, v1: np.ndarray, vmax, accel: float) -> float:
    vmax = np.broadcast_to(np.asarray(vmax, dtype=float), np.shape(length))
    peak = np.sqrt((2 * accel * length + v0 ** 2 + v1 ** 2) / 2)
    cruise = peak > vmax
    t_tri = (2 * peak - v0 - v1) / accel
    d_acc, d_dec = (vmax ** 2 - v0 ** 2) / (2 * accel), (vmax ** 2 - v1 ** 2) / (2 * accel)
    t_trap = (2 * vmax - v0 - v1) / accel + (length - d_acc - d_dec) / vmax
    return float(np.where(cruise, t_trap, t_tri).sum())


def plan_time(points: np.ndarray, nominal: np.ndarray, accel: float, deviation: float) -> float:
    """Seconds to run a chain of moves from rest to rest (trapezoidal profiles, GRBL's planner)."""
    v, length, nominal = _plan(np.asarray(points, dtype=float), nominal, accel, deviation)
    return _trapezoid_time(length, v[:-1], v[1:], nominal, accel) if len(length) else 0.0


def polyline_time(points: np.ndarray, feed: float, accel: float, deviation: float) -> float:
    """One polyline at ``feed`` from rest to rest."""
    points = np.asarray(points, dtype=float)
    return plan_time(points, np.full(len(points) - 1, float(feed)), accel, deviation)


def program_moves(paths: list[ToolPath], travel_speed: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The whole job as one chain.

    Vertices (n+1, 2) from the origin back to it, each move's nominal speed (n,) and whether it
    cuts (n,): G0 travel to each path (each pass), its G1 cuts.
    """
    pts, speed, cuts = [np.zeros((1, 2))], [], []
    for p in paths:
        for _ in range(p.passes):
            pts.append(p.points)
            speed += [travel_speed] + [p.feed] * (len(p.points) - 1)
            cuts += [False] + [True] * (len(p.points) - 1)
    pts.append(np.zeros((1, 2)))
    speed.append(travel_speed)
    cuts.append(False)
    return np.vstack(pts), np.array(speed, dtype=float), np.array(cuts, dtype=bool)


def motion_time(paths: list[ToolPath], travel_speed: float, accel: float, deviation: float) -> float:
    """Seconds for the whole job as GRBL plans it.

    One chain of G0 and G1 moves, at rest only at the start and the end, corners and feed
    changes slowed as the planner slows them.
    """
    points, speed, _ = program_moves(paths, travel_speed)
    return plan_time(points, speed, accel, deviation)


def constant_speed_time(paths: list[ToolPath], travel_speed: float) -> float:
    """Every move at its full speed from its first millimetre: a lower bound of the real time."""
    points, speed, _ = program_moves(paths, travel_speed)
    return float((np.linalg.norm(np.diff(points, axis=0), axis=1) / speed).sum())


def path_length(points: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


def polyline_lengths(polylines, closed=None) -> list[float]:
    """:func:`path_length` of each (k, 2) polyline, back to its first point where ``closed[i]``.

    The segment lengths of all in one array operation; each polyline's sum over its own slice, so
    every length is the same bit for bit as :func:`path_length` of that polyline alone.
    """
    polylines = list(polylines)
    if not polylines:
        return []
    closed = [False] * len(polylines) if closed is None else list(closed)
    chains = [np.concatenate([p, p[:1]]) if c else p for p, c in zip(polylines, closed, strict=True)]
    ends = np.cumsum([len(c) for c in chains])
    segments = np.linalg.norm(np.diff(np.concatenate(chains), axis=0), axis=1)
    starts = np.concatenate([[0], ends[:-1]])
    # segment j joins point j and j + 1: polyline i's run from starts[i] to ends[i] - 1 (the last joins the next one)
    return [float(segments[a:max(a, b - 1)].sum()) for a, b in zip(starts.tolist(), ends.tolist(), strict=True)]
