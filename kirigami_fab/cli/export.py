"""``kirigami-fab export``: solve a design (or read a solved folder) and write laser files.

    kirigami-fab export [SOLVED_DIR | INPUT.obj | --surface NAME] --material plywood1.5 --out OUT
                        [--type TYPE] [--formats dxf,svg,lbrn2,gcode]

With no design it exports the built-in default design (kirigami_fab.mesh.surfaces.DEFAULT_SURFACE)
solved with default settings. Writes OUT/sheet-NN.<ext>, OUT/manifest.json, OUT/sheets.png and OUT/report.html,
all or nothing.
"""
from __future__ import annotations

import sys
from pathlib import Path

from ..errors import DesignError
from ..fabrication import list_materials, load_material
from ..fabrication.materials import DEFAULT_MATERIAL
from ..io.registry import DEFAULT_FORMATS, EXTRA_FORMATS, WRITERS
from ..io.solved import read_solved
from ..mesh.surfaces import DEFAULT_SURFACE, parse_surface
from ..scale import solve_at_nominal_scale
from .options import add_units_argument, finite_number
from .solve import input_files, kind_name, kinds_help, load_input, sf_value


def add_parser(subparsers):
    p = subparsers.add_parser("export", help="write laser-cutter files (DXF, SVG, LightBurn, G-code) for a kirigami",
                              description=__doc__.split("\n\n")[0])
    p.add_argument("source", nargs="?", help="solved folder (from `kirigami-fab solve`) or a quad mesh .obj to solve first")
    p.add_argument("--surface", help="built-in design surface NAME[:params] to solve first (default: the built-in design)")
    p.add_argument("--type", dest="kind", type=kind_name, default="B", metavar="TYPE",
                   help=f"when solving: {kinds_help()}")
    p.add_argument("--sf", type=sf_value, default=None, metavar="SF|FILE",
                   help="box top-size factor when solving, 0..1 (default: the solver's)")
    p.add_argument("--material", default=DEFAULT_MATERIAL,
                   help=f"preset name or PATH.toml (default {DEFAULT_MATERIAL}; --list-materials shows the presets)")
    p.add_argument("--out", help="output folder (created; files of an earlier export there are replaced)")
    p.add_argument("--formats", default=",".join(DEFAULT_FORMATS),
                   help=f"comma-separated: {', '.join([*WRITERS, *EXTRA_FORMATS])} (default {','.join(DEFAULT_FORMATS)})")
    p.add_argument("--kerf-mode", choices=("geometry", "software"),
                   help="geometry: offset cuts by kerf/2 here; software: kerf 0, the laser software compensates")
    p.add_argument("--glue-tabs", dest="glue_tabs", action="store_true", default=None, help="glue tabs on split edges")
    p.add_argument("--no-glue-tabs", dest="glue_tabs", action="store_false", help="no glue tabs")
    p.add_argument("--bed", metavar="WxH", help="bed size in mm, overriding the preset (e.g. 300x200)")
    p.add_argument("--reproducible", action="store_true", help="byte-identical output for identical input (no dates)")
    p.add_argument("--no-preview", action="store_true", help="do not write sheets.png")
    p.add_argument("--no-report", action="store_true", help="do not write report.html")
    p.add_argument("--force", action="store_true", help="export even if the solve did not converge")
    p.add_argument("--list-materials", action="store_true", help="list the built-in material presets and exit")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress display")
    add_units_argument(p)
    p.set_defaults(run=run)
    return p


#: largest bed side accepted (mm)
BED_LIMIT_MM = 1e5


def _parse_bed(text: str, margin: float):
    """--bed WxH in mm; each side must leave room inside the material's margin."""
    from .main import CliError

    parts = text.lower().split("x")
    try:
        w, h = (finite_number(v) for v in parts) if len(parts) == 2 else (None, None)
    except ValueError:
        w = h = None
    if w is None:
        raise CliError(f"--bed: expected WIDTHxHEIGHT in mm, got {text[:40]!r}")
    smallest = 2 * margin + 20
    if not (smallest < w <= BED_LIMIT_MM and smallest < h <= BED_LIMIT_MM):
        raise CliError(f"--bed {text[:40]}: each side must be more than {smallest:g} mm (2 x the material's margin "
                       f"{margin:g} mm + 20) and at most {BED_LIMIT_MM:g} mm")
    return w, h


def load_design(args, progress=None, design=None):
    """The KirigamiResult to export: read a solved folder, or solve a mesh file / surface / the default.

    ``design``: (design, reference, cuts) already loaded (see :func:`load_source`).
    """
    if design is None:
        design = load_source(args)
    if not isinstance(design, tuple):
        return design                             # a solved folder
    from .. import SolveOptions, solve  # looked up on the package at call time (tests replace solve)

    mesh, reference, cuts = design
    options = SolveOptions(sf=args.sf, reference=reference, cuts=tuple(cuts) or None)
    return solve_at_nominal_scale(solve, mesh, args.kind, options, progress=progress)


def load_source(args):
    """A solved folder's KirigamiResult, or (design, reference, cuts) to solve (like ``solve``)."""
    from .main import CliError

    source = Path(args.source) if args.source else None
    if source is not None and args.surface:
        raise CliError("give either a SOLVED_DIR / INPUT.obj or --surface, not both")
    if source is not None and source.is_dir():
        return read_solved(source)
    if source is not None:
        if not source.is_file():
            raise DesignError(f"{source}: no such file or folder")
        return load_input(source, args.units)
    return parse_surface(args.surface or DEFAULT_SURFACE), None, ()


def run(args) -> int:
    from ..io.export import export_output, export_sheets, parse_formats   # shapely, the writers: not for --help
    from .main import CliError

    if args.list_materials:
        for name in list_materials():
            m = load_material(name)
            print(f"{name:18s} {m.description}")
        return 0
    if args.out is None:
        raise CliError("--out: an output folder is required")
    material = load_material(args.material)
    changes = {}
    if args.kerf_mode:
        changes["kerf_compensation"] = args.kerf_mode
    layout = {}
    if args.glue_tabs is not None:
        layout["glue_tabs"] = args.glue_tabs
    if args.bed:
        layout["bed_width"], layout["bed_height"] = _parse_bed(args.bed, material.layout.margin)
    if layout:
        changes["layout"] = layout
    if changes:
        material = material.with_options(**changes)
    formats = parse_formats(args.formats)

    quiet = args.quiet or not sys.stderr.isatty()

    def progress(stage, fraction=None, *_):
        if not quiet:
            pct = f" {100 * fraction:3.0f}%" if isinstance(fraction, (int, float)) else ""
            print(f"\rkirigami-fab export:{pct} {stage:40.40s}", end="", file=sys.stderr, flush=True)

    with export_output(args.out, inputs=input_files(args)) as output:     # refused before the solve
        design = load_source(args)
        result = load_design(args, progress=None if quiet else progress, design=design)
        if not result.converged and not args.force:
            failed = ", ".join(result.failed) or "unknown"
            raise CliError(f"the design did not converge ({failed}); fix it or pass --force to export anyway")
        manifest = export_sheets(result, material, output, formats=formats, reproducible=args.reproducible,
                                 progress=progress, preview=not args.no_preview, report=not args.no_report)
    if not quiet:
        print(file=sys.stderr)
    n = len(manifest["sheets"])
    minutes = manifest["estimated_job_seconds"] / 60
    print(f"{args.out}: {n} sheet(s), {len(manifest['parts'])} part(s), {material.name}, "
          f"cut {manifest['through_cut_length_mm'] / 1000:.2f} m, total path {manifest['total_cut_length_mm'] / 1000:.2f} m, "
          f"about {minutes:.1f} min of laser time (at least {manifest['estimated_job_seconds_lower_bound'] / 60:.1f} min at constant speed)")
    return 0
