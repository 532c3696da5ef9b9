"""``kirigami-fab solve (INPUT.obj | --surface NAME) --type KIND --out DIR`` (kinds: :mod:`kirigami_fab.kinds`)."""
from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import numpy as np

from .. import pipeline   # pipeline.solve looked up at call time: tests replace it
from ..errors import DesignError
from ..io.sf_map import read_sf_file
from ..io.solved import solved_output, write_solved
from ..kinds import all_kinds, defaults_help, get_kind, kind_names
from ..mesh.quadmesh import QuadMesh
from ..mesh.surfaces import DEFAULT_SURFACE, parse_surface
from ..scale import solve_at_nominal_scale, warn_implausible_size
from ..solver.options import LMOptions, SolveOptions
from .options import UNITS, add_units_argument, bounded_float, bounded_int


def kinds_help() -> str:
    return "kirigami type (default B, any case): " + "; ".join(f"{spec.name}: {spec.description}"
                                                                for spec in all_kinds())


def sf_help() -> str:
    differ = sorted({spec.defaults.sf for spec in all_kinds() if spec.defaults.sf not in (None, 0.5)}, reverse=True)
    named = "; ".join(f"{', '.join(s.name for s in all_kinds() if s.defaults.sf == v)}: {v:g}" for v in differ)
    return f"default 0.5; {named}"


def add_design_arguments(parser) -> None:
    """Design and solver options shared by ``solve`` and ``export``."""
    parser.add_argument("--surface", metavar="NAME[:k=v,...]",
                        help="built-in design surface, e.g. enneper:n=16,size=200 (default when no INPUT)")
    parser.add_argument("--type", default="B", type=kind_name, metavar="TYPE", help=kinds_help())
    parser.add_argument("--sf", type=sf_value, default=None, metavar="SF|FILE",
                        help="top-size factor s_f of the boxes, 0..1, or a file with one value per base face "
                             f"({sf_help()})")
    pyramid_kinds = ", ".join(spec.name for spec in all_kinds() if spec.allows_pyramid and not spec.pyramid)
    parser.add_argument("--pyramid", action="store_true",
                        help=f"pyramid boxes (top shrunk to a point; {pyramid_kinds})")
    parser.add_argument("--hexagons", action="store_true",
                        help="double-sided boxes: the two side faces at each base edge form a planar hexagon")
    parser.add_argument("--cut", action="append", type=vertex_polyline, default=None, metavar="I,J,K,...",
                        help="cut the base mesh open along this polyline of base-vertex indices (repeatable)")
    parser.add_argument("--no-umbilic-cuts", action="store_true",
                        help="C: keep the unfolding one sheet at inner vertices of valence >= 6 (it does not "
                             "converge there; by default it is cut along every other mesh line from them)")
    cutting = ", ".join(f"{spec.name} {spec.auto_cut_expansion:g}x" for spec in all_kinds()
                        if spec.auto_cut_expansion is not None)
    parser.add_argument("--no-auto-cuts", action="store_true",
                        help="keep the unfolding one sheet even where it expands more than the boxes absorb (by "
                             f"default {cutting} over the least expanded cell: cut along mesh lines, closed in M)")
    parser.add_argument("--no-repair", action="store_true",
                        help="leave a few flipped or overlapping faces of the unfolding as the optimisation left them "
                             "(by default they are re-seeded and optimised again)")
    parser.add_argument("--proximity", default="plane", choices=["plane", "surface"],
                        help="reference term: tangent planes re-projected between rounds (plane) or closest points "
                             "on the original surface at every evaluation (surface)")
    parser.add_argument("--no-collisions", action="store_true", help="skip the collision check of the folded M")
    parser.add_argument("--wplanarity", type=bounded_float("--wplanarity", 0.0, 1e6), default=None,
                        help=f"planarity weight, 0..1e6 (default {defaults_help('w_planarity')})")
    umbilic = ", ".join(f"{spec.name} {spec.umbilic_height:g}" for spec in all_kinds() if spec.umbilic_height)
    parser.add_argument("--height", type=bounded_float("--height", 1e-3, 100.0), default=None,
                        help=f"box height / mean edge length (default {defaults_help('height')}; with an inner "
                             f"vertex of valence >= 6: {umbilic})")
    parser.add_argument("--minimal-height", action="store_true", help="boxes as low as the surface allows (Fig. 15)")
    parser.add_argument("--wfair", type=bounded_float("--wfair", 0.0, 1e6), default=None,
                        help=f"fairness weight w_fair, 0..1e6 (default {defaults_help('w_fair')})")
    parser.add_argument("--iterations", type=bounded_int("--iterations", 0, 100000), default=None,
                        help=f"maximum LM iterations (default {defaults_help('iterations')})")
    parser.add_argument("--backend", default="auto", choices=["auto", "cholmod", "superlu"],
                        help="sparse linear solver (default: CHOLMOD if installed)")
    parser.add_argument("--quiet", action="store_true", help="no progress display")
    add_units_argument(parser)


def kind_name(text: str) -> str:
    """--type value (a name or alias, any case), as the registry spells the kind."""
    try:
        return get_kind(text).name
    except DesignError:
        raise argparse.ArgumentTypeError(f"unknown type {text!r}; choose from {', '.join(kind_names())}") from None


def sf_value(text: str):
    """--sf: a number from 0 to 1, or the path of a file with one s_f per base face."""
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
    items = [item for item in text.replace(" ", "").split(",") if item]
    if not items or not all(re.fullmatch(r"[0-9]{1,9}", item) for item in items):
        raise argparse.ArgumentTypeError(f"expected comma-separated base-vertex indices, got {text[:40]!r}")
    return [int(item) for item in items]


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("solve", help="compute M and its unfolding M-bar, verify them, write OBJ/report/preview",
                              description="Compute a box kirigami from a quad mesh or a built-in surface.")
    p.add_argument("input", nargs="?", metavar="INPUT", help="base mesh (quad OBJ, mm)")
    p.add_argument("--reference", default=None, metavar="REF",
                   help="surface the base vertices stay on and Pr-Err is measured against: the STL/OBJ/PLY "
                        "(triangles or quads) that 'kirigami-fab base' made INPUT from (default: INPUT itself)")
    p.add_argument("--reference-units", choices=tuple(UNITS), default=None,
                   help="unit of the reference's coordinates (default: as --units)")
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
    from ..io.load import load_design_with_cuts   # loads the base-mesh generator: not for --help

    loaded = load_design_with_cuts(path, units_per_mm=UNITS[units])
    warn_implausible_size(loaded.mesh.vertices, str(path))
    return loaded.mesh, loaded.reference, loaded.cuts


def load_design(args):
    """(design, reference, cuts) named by INPUT or --surface (the default surface when neither)."""
    if args.input and args.surface:
        raise DesignError("give either INPUT or --surface, not both")
    if args.input:
        return load_input(args.input, getattr(args, "units", "mm"))
    return parse_surface(args.surface or DEFAULT_SURFACE), None, ()


def solve_options(args, reference=None, cuts=()):
    """The SolveOptions of the design arguments (an s_f file is read here)."""
    sf = args.sf
    if isinstance(sf, str):
        sf = read_sf_file(sf)
    return SolveOptions(sf=sf, height=args.height, minimal_height=args.minimal_height, w_fair=args.wfair,
                        w_planarity=args.wplanarity, pyramid=args.pyramid, hexagons=args.hexagons,
                        cuts=tuple(cuts) or None, reference=reference, proximity=args.proximity,
                        collisions=not args.no_collisions, umbilic_cuts=not args.no_umbilic_cuts,
                        auto_cuts=not args.no_auto_cuts, repair_defects=not args.no_repair,
                        lm=LMOptions(iterations=args.iterations, backend=args.backend))


def read_reference(path, units: str = "mm"):
    """The --reference mesh file in mm, validated and repaired as ``base`` reads its input."""
    from ..io.load import scaled_mesh
    from ..io.trimesh_reader import read_tri_surface_repaired   # trimesh loads only when a reference is read

    try:
        return scaled_mesh(read_tri_surface_repaired(path)[0], UNITS[units])
    except DesignError as exc:
        raise DesignError(f"--reference {exc}") from None


def design_reference(surface, design, quiet: bool):
    """(vertices, triangles) of a --reference for ``design``: noise smoothed as ``base`` smooths it."""
    from ..basemesh.remesh import noise_free_reference

    quad_edge = float(np.sqrt(np.mean(design.face_areas))) if isinstance(design, QuadMesh) else 0.0
    if quad_edge > 0:
        surface, note = noise_free_reference(surface, quad_edge)
        if note and not quiet:
            print(f"kirigami-fab: {note}", file=sys.stderr)
    return np.asarray(surface.vertices), np.asarray(surface.faces)


def solve_from_args(args):
    given_reference = None
    if getattr(args, "reference", None):      # read first: a bad file is refused before any work
        given_reference = read_reference(args.reference, args.reference_units or getattr(args, "units", "mm"))
    design, reference, file_cuts = load_design(args)
    if given_reference is not None:
        reference = design_reference(given_reference, design, args.quiet)
    cuts = list(file_cuts) + list(args.cut or [])
    options = solve_options(args, reference, cuts)
    progress = Progress(args.quiet)
    result = solve_at_nominal_scale(pipeline.solve, design, args.type, options, progress=progress)
    progress.done()
    if file_cuts and not args.quiet:        # after the solve: a bad --cut is reported alone
        n = len(file_cuts)
        print(f"kirigami-fab: {n} cut{'s' if n != 1 else ''} from {args.input} (closed in M, open in M-bar)",
              file=sys.stderr)
    return result


def input_files(args) -> list:
    """The files a command reads (an output folder must not hold them)."""
    files = [getattr(args, name, None) for name in ("input", "source", "reference")]
    sf = getattr(args, "sf", None)
    return [f for f in files + [sf if isinstance(sf, str) else None] if f]


def run(args) -> int:
    with solved_output(args.out, inputs=input_files(args)) as output:   # refused before the solve
        result = solve_from_args(args)
        write_solved(result, output, preview=not args.no_preview, report=not args.no_report)
    print(result.summary())
    if not result.converged:
        print(f"kirigami-fab: the result did not converge ({'; '.join(result.failed)}); outputs written to {args.out}"
              " for inspection", file=sys.stderr)
        return 1
    return 0
