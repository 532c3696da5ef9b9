"""Entry point ``kirigami-fab``. Subcommands live in sibling modules registered in COMMANDS.

Each module defines ``add_parser(subparsers)`` and ``run(args) -> int`` and does its own heavy
imports inside ``run`` so that a missing optional dependency disables only that subcommand.
"""
from __future__ import annotations

import argparse
import importlib
import sys
import warnings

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


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="kirigami-fab", description="Freeform quad-based box kirigami: solve, verify, fabricate.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, module_name in COMMANDS.items():
        try:
            module = importlib.import_module(f"{__package__}.{module_name}")
        except ModuleNotFoundError as exc:
            if exc.name and exc.name.startswith(f"{__package__}.{module_name}"):
                continue  # subcommand not built yet
            raise
        module.add_parser(sub)
    return parser


def _show_warning(message, category, filename, lineno, file=None, line=None):
    # one line for the user, not the source line Python shows by default
    print(f"kirigami-fab: warning: {message}", file=sys.stderr if file is None else file)


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _show_warning
            return int(args.run(args) or 0)
    except KirigamiError as exc:
        print(f"kirigami-fab: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("kirigami-fab: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
