"""``solve --no-auto-cuts`` and ``--no-repair`` switch the automatic cuts and the local repair off."""
from __future__ import annotations

from kirigami_fab.cli.main import build_parser
from kirigami_fab.cli.solve import solve_options


def _options(*argv):
    return solve_options(build_parser().parse_args(["solve", "--surface", "enneper:n=4", "--out", "out", *argv]))


def test_cuts_and_repair_are_on_by_default():
    options = _options()
    assert options.auto_cuts and options.repair_defects


def test_the_switches_turn_them_off():
    options = _options("--no-auto-cuts", "--no-repair")
    assert not options.auto_cuts and not options.repair_defects
