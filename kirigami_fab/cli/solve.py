"""``kirigami-fab solve (INPUT.obj | --surface NAME) --type B|CB|C|support|gsupport|double|pyramid --out DIR``."""
from __future__ import annotations

import sys

from .options import add_units_argument, bounded_float, bounded_int


def add_design_arguments(parser) -> None:
    """Design and solver options shared by ``solve`` and ``export``."""
    parser.add_argument("--surface", metavar="NAME[:k=v,...]",
                        help="built-in design surface, e.g. enneper:n=16,size=200 (default when no INPUT)")
    parser.add_argument("--type", default="B", type=kind_name, metavar="TYPE",
                        help="kirigami type: B, CB, C (checkerboard), support, gsupport (generalized support "
                             "structure), double (double-sided boxes), pyramid (default B)")
    parser.add_argument("--sf", type=sf_value, default=None, metavar="SF|FILE",
                        help="top-size factor s_f of the boxes, 0..1, or a file with one value per base face "
                             "(default 1 for C and support structures, else 0.5)")
    parser.add_argument("--pyramid", action="store_true", help="pyramid boxes (top shrunk to a point; B, CB, double)")
    parser.add_argument("--hexagons", action="store_true",
                        help="double-sided boxes: the two side faces at each base edge form a planar hexagon")
    parser.add_argument("--cut", action="append", type=vertex_polyline, default=None, metavar="I,J,K,...",
                        help="cut the base mesh open along this polyline of base-vertex indices (repeatable)")
    parser.add_argument("--no-umbilic-cuts", action="store_true",
                        help="C: keep the unfolding one sheet at inner vertices of valence >= 6 (it does not "
                             "converge there; by default it is cut along every other mesh line from them)")
    parser.add_argument("--proximity", default="plane", choices=["plane", "surface"],
                        help="reference term: tangent planes re-projected between rounds (plane) or closest points "
                             "on the original surface at every evaluation (surface)")
    parser.add_argument("--no-collisions", action="store_true", help="skip the collision check of the folded M")
    parser.add_argument("--wplanarity", type=bounded_float("--wplanarity", 0.0, 1e6), default=None,
                        help="planarity weight, 0..1e6 (default per type)")
    parser.add_argument("--height", type=bounded_float("--height", 1e-3, 100.0), default=None,
                        help="box height / mean edge length (default 0.3; CB 0.5; with an inner vertex of "
                             "valence >= 6: CB 0.3, cut C 0.6)")
    parser.add_argument("--minimal-height", action="store_true", help="boxes as low as the surface allows (Fig. 15)")
    parser.add_argument("--wfair", type=bounded_float("--wfair", 0.0, 1e6), default=None,
                        help="fairness weight w_fair, 0..1e6 (default 1e-4; C: 1e-3)")
    parser.add_argument("--iterations", type=bounded_int("--iterations", 0, 100000), default=None,
                        help="maximum LM iterations (default 50; C: 300)")
    parser.add_argument("--backend", default="auto", choices=["auto", "cholmod", "superlu"],
                        help="sparse linear solver (default: CHOLMOD if installed)")
    parser.add_argument("--quiet", action="store_true", help="no progress display")
    add_units_argument(parser)


def kind_name(text: str) -> str:
    """--type value, case-insensitive, as the topology spells it."""
    import argparse

    from ..topology import KINDS

    for kind in KINDS:
        if text.lower() == kind.lower():
            return kind
    raise argparse.ArgumentTypeError(f"unknown type {text!r}; choose from {', '.join(KINDS)}")


def sf_value(text: str):
    """--sf: a number from 0 to 1, or the path of a file with one s_f per base face."""
    import argparse
    from pathlib import Path

    try:
        value = float(text)
    except ValueError:
        if not Path(text).is_file():
            raise argparse.ArgumentTypeError(f"file {text[:40]!r} not found (expected a number from 0 to 1 "
                                             "or a file of one value per base face)") from None
        return text
    if not 0.0 <= value <= 1.0:          # also refuses nan and inf
        raise argparse.ArgumentTypeError(f"must be from 0 to 1, got {text[:40]}")
    return value


def vertex_polyline(text: str) -> list[int]:
    import argparse
    import re

    items = [item for item in text.replace(" ", "").split(",") if item]
    if not items or not all(re.fullmatch(r"[0-9]{1,9}", item) for item in items):
        raise argparse.ArgumentTypeError(f"expected comma-separated base-vertex indices, got {text[:40]!r}")
    return [int(item) for item in items]


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("solve", help="compute M and its unfolding M-bar, verify them, write OBJ/report/preview",
                              description="Compute a box kirigami from a quad mesh or a built-in surface.")
    p.add_argument("input", nargs="?", metavar="INPUT", help="base mesh (quad OBJ, mm)")
    add_design_arguments(p)
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--no-preview", action="store_true", help="skip preview.png")
    p.add_argument("--no-report", action="store_true", help="skip report.html (the page to open in a browser)")
    p.set_defaults(run=run)


class Progress:
    """One status line on stderr, rewritten in place when stderr is a terminal."""

    def __init__(self, quiet: bool):
        self.quiet = quiet
        self.tty = sys.stderr.isatty()
        self.stage = None

    def __call__(self, stage: str, iteration: int, cost: float) -> None:
        if self.quiet:
            return
        if self.tty:
            if stage != self.stage and self.stage is not None:
                sys.stderr.write("\n")            # keep the last line of the previous stage
            sys.stderr.write(f"\r{stage}: iteration {iteration:3d}  cost {cost:.3e}   ")
        elif stage != self.stage or iteration % 5 == 0:
            sys.stderr.write(f"{stage}: iteration {iteration} cost {cost:.3e}\n")
        self.stage = stage
        sys.stderr.flush()

    def done(self) -> None:
        if not self.quiet and self.tty:
            sys.stderr.write("\n")


def load_input(path, units: str = "mm"):
    """(design, reference, cuts) of a mesh file, in mm, with its degenerate geometry refused.

    A triangle or mixed mesh becomes a generated base mesh whose reference is the input surface
    and whose cuts are the generator's; a quad OBJ brings its ``l`` lines as cuts.
    """
    from ..mesh.load import load_design_with_cuts
    from ..scale import warn_implausible_size
    from .options import UNITS

    loaded = load_design_with_cuts(path, units_per_mm=UNITS[units])
    warn_implausible_size(loaded.mesh.vertices, str(path))
    return loaded.mesh, loaded.reference, loaded.cuts


def load_design(args):
    """(design, reference, cuts) named by INPUT or --surface (the default surface when neither)."""
    from ..errors import DesignError
    from ..mesh.surfaces import DEFAULT_SURFACE, parse_surface

    if args.input and args.surface:
        raise DesignError("give either INPUT or --surface, not both")
    if args.input:
        return load_input(args.input, getattr(args, "units", "mm"))
    return parse_surface(args.surface or DEFAULT_SURFACE), None, ()


def solve_options(args) -> dict:
    """Keyword arguments of solve() from the design options (defaults where a command lacks one)."""
    get = lambda name, default=None: getattr(args, name, default)  # noqa: E731
    return dict(sf=get("sf"), height=get("height"), minimal_height=get("minimal_height", False), w_fair=get("wfair"),
                iterations=get("iterations"), backend=get("backend", "auto"), pyramid=get("pyramid", False),
                hexagons=get("hexagons", False), proximity=get("proximity", "plane"),
                collisions=not get("no_collisions", False), w_planarity=get("wplanarity"),
                umbilic_cuts=not get("no_umbilic_cuts", False))


def solve_from_args(args, design=None, progress=None):
    """Solve the design the arguments name (``design``: (design, reference, cuts) already loaded)."""
    from ..scale import solve_at_nominal_scale
    from ..solver.solve import solve

    design, reference, file_cuts = design if design is not None else load_design(args)
    cuts = list(file_cuts) + list(getattr(args, "cut", None) or [])
    progress = progress if progress is not None else Progress(getattr(args, "quiet", False))
    kind = getattr(args, "type", None) or getattr(args, "kind", "B")
    result = solve_at_nominal_scale(solve, design, kind=kind, reference=reference, progress=progress,
                                    cuts=cuts or None, **solve_options(args))
    if hasattr(progress, "done"):
        progress.done()
    if file_cuts and not getattr(args, "quiet", False):
        n = len(file_cuts)
        print(f"kirigami-fab: {n} cut{'s' if n != 1 else ''} from {args.input} (closed in M, open in M-bar)",
              file=sys.stderr)
    return result


def input_files(args) -> list:
    """The files a command reads (an output folder must not hold them)."""
    files = [getattr(args, name, None) for name in ("input", "source")]
    sf = getattr(args, "sf", None)
    return [f for f in files + [sf if isinstance(sf, str) else None] if f]


def run(args) -> int:
    from ..io.solved import solved_output, write_solved

    with solved_output(args.out, inputs=input_files(args)) as output:   # refused before the solve
        result = solve_from_args(args)
        write_solved(result, output, preview=not args.no_preview, report=not args.no_report)
    print(result.summary())
    if not result.converged:
        print(f"kirigami-fab: the result did not converge ({'; '.join(result.failed)}); outputs written to {args.out}"
              " for inspection", file=sys.stderr)
        return 1
    return 0
