"""The error boundary of the CLI and the FreeCAD workbench.

Inside :func:`error_boundary` every failure of a computation becomes a
:class:`~kirigami_fab.errors.KirigamiError` with a one-line message: our own errors pass
through, anything else (a LinAlgError, a GEOS error, a MemoryError, an OSError of a writer)
becomes a :class:`~kirigami_fab.errors.ComputationError` or
:class:`~kirigami_fab.errors.ExportError` naming the input and the step where it broke.
Ctrl-C and SystemExit are not touched.
"""
from __future__ import annotations

import contextlib
import traceback

from .errors import ComputationError, ExportError, KirigamiError

#: longest message text kept from a foreign exception
MESSAGE_LIMIT = 160


def one_line(text: str, limit: int = MESSAGE_LIMIT) -> str:
    """``text`` on one line, cut to ``limit`` characters."""
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _failing_step(exc: BaseException) -> str:
    """The innermost kirigami_fab function the exception passed through, e.g. 'solver.lm.solve'."""
    step = ""
    for frame in traceback.extract_tb(exc.__traceback__):
        parts = frame.filename.replace("\\", "/").split("/")
        if "kirigami_fab" in parts:
            module = ".".join(parts[parts.index("kirigami_fab") + 1:])[: -len(".py")]
            step = f"{module}.{frame.name}"
    return step


def as_kirigami_error(exc: Exception, subject: str) -> KirigamiError:
    """The one-line KirigamiError for ``exc`` raised while computing ``subject``."""
    if isinstance(exc, KirigamiError):
        return exc
    step = _failing_step(exc)
    where = f" (in {step})" if step else ""
    if isinstance(exc, MemoryError):
        return ComputationError(f"{subject}: ran out of memory{where}; the design or an option is too large")
    if isinstance(exc, ImportError):
        return ComputationError(f"{subject}: a required package is missing{where}: {one_line(exc)}; install it "
                                "into the Python that runs kirigami_fab")
    if isinstance(exc, OSError):
        name = f" {exc.filename}" if getattr(exc, "filename", None) else ""
        return ExportError(f"{subject}: cannot write{name} ({one_line(exc.strerror or exc)})")
    detail = one_line(f"{type(exc).__name__}: {exc}")
    return ComputationError(f"{subject}: the computation failed{where}: {detail}; the input is degenerate "
                            "or an option is out of range")


@contextlib.contextmanager
def error_boundary(subject: str):
    """Turn every exception raised inside into a one-line KirigamiError about ``subject``."""
    try:
        yield
    except KirigamiError:
        raise
    except Exception as exc:        # the boundary: everything else is reported, not a traceback
        raise as_kirigami_error(exc, subject) from exc
