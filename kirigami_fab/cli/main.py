"""Entry point ``kirigami-fab``. Subcommands live in sibling modules registered in COMMANDS.

Each module defines ``add_parser(subparsers)`` and ``run(args) -> int`` and does its own heavy
imports inside ``run`` so that a missing optional dependency disables only that subcommand.
"""
from __future__ import annotations

import argparse
import importlib
import signal
import sys
import threading
import warnings

from ..boundary import error_boundary, one_line
from ..errors import KirigamiError

# subcommand name -> module under kirigami_fab.cli
COMMANDS = {
    "solve": "solve",
    "export": "export",
    "base": "base",
    "report": "report",
}


class CliError(KirigamiError, ValueError):
    """A bad command-line value (the message names the option)."""


class Terminated(BaseException):
    """SIGTERM arrived: unwind (so staging folders and locks are cleaned up) and exit 143."""


class OneLineParser(argparse.ArgumentParser):
    """argparse that reports a bad command line in one line instead of the usage block."""

    def error(self, message):
        self.exit(2, f"kirigami-fab: error: {one_line(message)} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="kirigami-fab", description="Freeform quad-based box kirigami: solve, verify, fabricate.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for module_name in COMMANDS.values():
        importlib.import_module(f"{__package__}.{module_name}").add_parser(sub)
    return parser


def _show_warning(message, category, filename, lineno, file=None, line=None):
    # one line for the user, not the source line Python shows by default
    print(f"kirigami-fab: warning: {one_line(message, 400)}", file=sys.stderr if file is None else file)


def _report_warnings(caught, code: int) -> None:
    """Our warnings one line each (once), numerical RuntimeWarnings folded into one line.

    A run that failed (exit 2) shows only its error line; one that did not converge (exit 1)
    drops the numerical warnings (its verdict line says what matters).
    """
    if code not in (0, 1):
        return
    failed = code != 0
    seen, numerical = set(), []
    for w in caught:
        text = one_line(w.message, 400)
        if issubclass(w.category, RuntimeWarning):
            numerical.append(text)
        elif text not in seen:
            seen.add(text)
            _show_warning(text, w.category, w.filename, w.lineno)
    if numerical and not failed:
        more = f" (and {len(numerical) - 1} more)" if len(numerical) > 1 else ""
        _show_warning(f"numerical: {numerical[0]}{more}", RuntimeWarning, "", 0)


def subject_of(args) -> str:
    """What the command works on, for error messages: the input file, the surface, or the command."""
    for name in ("input", "source"):
        value = getattr(args, name, None)
        if value:
            return str(value)
    surface = getattr(args, "surface", None)
    return f"--surface {surface}" if surface else f"kirigami-fab {getattr(args, 'command', '')}".strip()


def _terminate(signum, frame):
    raise Terminated()


def main(argv=None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:          # --help, or a bad command line already reported in one line
        return int(exc.code or 0) if not isinstance(exc.code, str) else 2
    previous = signal.signal(signal.SIGTERM, _terminate) if threading.current_thread() is threading.main_thread() else None
    caught = []
    code = 2
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("default")
            for category in (DeprecationWarning, PendingDeprecationWarning, FutureWarning):
                warnings.simplefilter("ignore", category)     # libraries' notes to developers, not users
            with error_boundary(subject_of(args)):
                code = int(args.run(args) or 0)
                return code
    except KirigamiError as exc:
        print(f"kirigami-fab: error: {one_line(exc, 2000)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("kirigami-fab: interrupted", file=sys.stderr)
        code = 130
        return 130
    except Terminated:
        print("kirigami-fab: terminated", file=sys.stderr)
        code = 143
        return 143
    finally:
        _report_warnings(caught or [], code)
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
