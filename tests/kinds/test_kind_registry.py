"""The registry of kinds (kirigami_fab.kinds): lookup, the settings solve() takes from it, and
the CLI reading its choices and defaults from it."""
from __future__ import annotations

import argparse
import warnings

import pytest

from kirigami_fab import DesignError, LMOptions, SolveOptions, parse_surface, solve
from kirigami_fab.cli.main import build_parser
from kirigami_fab.cli.solve import add_design_arguments
from kirigami_fab.kinds import COMMON_DEFAULTS, all_kinds, build_topology, get_kind, kind_names


def test_names_and_aliases_are_found_in_any_case():
    for spec in all_kinds():
        for name in (spec.name, *spec.aliases):
            assert get_kind(name.upper()) is spec
            assert get_kind(name.lower()) is spec
    assert get_kind("Checkerboard").name == "C"
    with pytest.raises(DesignError, match="unknown kirigami type 'hexagonal'; expected one of B, CB, C"):
        get_kind("hexagonal")


def test_no_name_or_alias_is_shared():
    keys = [key.lower() for spec in all_kinds() for key in (spec.name, *spec.aliases)]
    assert len(keys) == len(set(keys))
    assert len({spec.position for spec in all_kinds()}) == len(all_kinds())


def test_topology_kind_is_the_registered_name():
    base = parse_surface("torus:n=4").base_mesh()
    for alias, name in (("b", "B"), ("cb", "CB"), ("SUPPORT", "support"), ("double-sided", "double")):
        assert build_topology(base, alias).kind == name


def test_pyramid_option_keeps_the_kinds_own_settings():
    """CB with pyramid boxes solves with CB's settings (iterations, exact fairness Hessian) and
    pyramid's over them (height, no prefit) -- the pyramid option used to replace CB's whole row."""
    cb, pyramid = get_kind("CB"), get_kind("pyramid")
    resolved = cb.solver_defaults(pyramid=True)
    assert (resolved.iterations, resolved.lag_regularisers) == (cb.defaults.iterations, cb.defaults.lag_regularisers)
    assert resolved.height == pyramid.defaults.height
    assert resolved.prefit_iterations == pyramid.defaults.prefit_iterations
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = solve(parse_surface("torus:n=4"), "CB", SolveOptions(pyramid=True))
    assert result.parameters["iterations_max"] == cb.defaults.iterations == 100      # B's is 50
    assert result.parameters["height"] == pyramid.defaults.height
    assert result.parameters["pyramid"] is True


def test_kind_settings_reach_the_solve():
    result = solve(parse_surface("torus:n=4"), "c", SolveOptions(collisions=False, lm=LMOptions(iterations=1)))
    c = get_kind("C")
    assert result.kind == "C"
    assert result.parameters["w_fair"] == c.defaults.w_fair != COMMON_DEFAULTS.w_fair
    assert result.parameters["w_planarity"] == c.defaults.w_planarity
    assert result.parameters["sf"] == c.defaults.sf == 1.0


def _solve_help() -> str:
    parser = argparse.ArgumentParser()
    add_design_arguments(parser)
    return " ".join(parser.format_help().split())      # unwrapped


def test_cli_help_lists_every_kind_and_its_defaults():
    text = _solve_help()
    assert all(f"{spec.name}: {spec.description}" in text for spec in all_kinds())
    assert f"w_fair (default {COMMON_DEFAULTS.w_fair:g}; C {get_kind('C').defaults.w_fair:g})" in text
    assert f"CB {get_kind('CB').defaults.iterations:g}" in text
    assert f"(default {COMMON_DEFAULTS.height:g}; CB {get_kind('CB').defaults.height:g};" in text


def test_cli_type_accepts_aliases_in_any_case(tmp_path):
    parser = build_parser()
    args = parser.parse_args(["solve", "--surface", "torus:n=4", "--type", "GSupport", "--out", str(tmp_path)])
    assert args.type == "gsupport" and args.type in kind_names()
