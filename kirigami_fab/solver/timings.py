"""Wall-clock phase timings of a solve (report.json "timings", ``KirigamiResult.timings``).

A :class:`Timings` recorder is made active for the length of a solve (``@recorded`` on the solve
function, or ``with Timings().active():``). The solve marks the end of each of its stages with
``lap("name")``: the time since the previous lap. Code anywhere below marks its own phases with
``with phase("name"):``; the LM's measured parts enter with ``add_lm``. All are no-ops when no
recorder is active, so library functions called on their own pay nothing. Times are exclusive: a
phase nested in another (flatten inside correspondence, collisions inside verify) is not counted
again in the enclosing one, so the phases add up to the total.
"""
from __future__ import annotations

import contextvars
import dataclasses
import functools
import time
from contextlib import contextmanager

_ACTIVE: contextvars.ContextVar["Timings | None"] = contextvars.ContextVar("kirigami_fab_timings", default=None)


class Timings:
    """Accumulates exclusive seconds per phase name."""

    def __init__(self):
        self.seconds: dict[str, float] = {}
        self._start = time.perf_counter()
        self._open: list[list] = [[None, self._start, 0.0]]   # [name, start, seconds of nested phases]

    def add(self, name: str, seconds: float) -> None:
        """Count ``seconds`` to ``name`` (measured elsewhere, e.g. by the LM), out of the open phase."""
        self.seconds[name] = self.seconds.get(name, 0.0) + seconds
        self._open[-1][2] += seconds

    def lap(self, name: str) -> None:
        """Count the time since the previous lap (less the phases inside it) to ``name``."""
        frame = self._open[0]
        now = time.perf_counter()
        elapsed = now - frame[1] - frame[2]
        frame[1], frame[2] = now, 0.0
        self.seconds[name] = self.seconds.get(name, 0.0) + elapsed

    @contextmanager
    def phase(self, name: str):
        entry = [name, time.perf_counter(), 0.0]
        self._open.append(entry)
        try:
            yield self
        finally:
            self._open.pop()
            elapsed = time.perf_counter() - entry[1]
            self.seconds[name] = self.seconds.get(name, 0.0) + elapsed - entry[2]
            self._open[-1][2] += elapsed

    @contextmanager
    def active(self):
        token = _ACTIVE.set(self)
        try:
            yield self
        finally:
            _ACTIVE.reset(token)

    def as_dict(self, digits: int = 4) -> dict:
        """The phases, "other" (time in no phase) and "total" since the recorder was made."""
        total = time.perf_counter() - self._start
        out = {k: round(v, digits) for k, v in self.seconds.items()}
        out["other"] = round(max(total - sum(self.seconds.values()), 0.0), digits)
        out["total"] = round(total, digits)
        return out


@contextmanager
def phase(name: str):
    """Time the block as phase ``name`` of the active recorder (nothing without one)."""
    recorder = _ACTIVE.get()
    if recorder is None:
        yield None
    else:
        with recorder.phase(name):
            yield recorder


def add(name: str, seconds: float) -> None:
    """Count seconds measured by the caller to phase ``name`` of the active recorder."""
    recorder = _ACTIVE.get()
    if recorder is not None:
        recorder.add(name, seconds)


def lap(name: str) -> None:
    """End the active recorder's current stage as ``name`` (see :meth:`Timings.lap`)."""
    recorder = _ACTIVE.get()
    if recorder is not None:
        recorder.lap(name)


LM_PARTS = ("setup", "analyse", "assemble", "factor", "solve")


def add_lm(seconds: dict) -> None:
    """The parts of one LM run (LMResult.seconds) as lm_setup, lm_analyse.

    lm_assemble (residuals, Jacobians, normal matrix), lm_factor and lm_solve.
    """
    for part in LM_PARTS:
        if part in seconds:
            add(f"lm_{part}", seconds[part])


def recorded(function):
    """Run ``function`` with a recorder active and put its phases into ``parameters["timings"]``.

    ``function`` returns a result with a ``parameters`` dict.
    """
    @functools.wraps(function)
    def timed(*args, **kwargs):
        recorder = Timings()
        with recorder.active():
            result = function(*args, **kwargs)
        return dataclasses.replace(result, parameters={**result.parameters, "timings": recorder.as_dict()})
    return timed
