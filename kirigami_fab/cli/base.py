"""``kirigami-fab base INPUT --field principal|arap|guide --faces N --out B.obj``.

INPUT is a triangle or mixed mesh (STL, OBJ, PLY): a base mesh is generated along the chosen
field and optimised to an orthogonal (arap, guide) or principal (principal) net. INPUT may also
be a quad mesh (all faces quads): then it is improved in place towards the chosen net, staying
on ``--reference`` (default: its own surface). Writes the quad OBJ atomically, with the
quality figures in its header and the cuts the unfolding needs as ``l`` polylines (``solve``
closes them in M and opens them in M-bar), and optionally a JSON report.
"""
from __future__ import annotations

import argparse

from .options import add_units_argument, bounded_float, bounded_int


def _guide(text: str):
    parts = text.replace(",", " ").split()
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"expected three numbers x,y,z, got {text[:40]!r}")
    return tuple(bounded_float("--guide", -1e6, 1e6)(p) for p in parts)


def _denoise(text: str):
    if text == "auto":
        return "auto"
    return bounded_float("--denoise", 0.0, 1e9)(text)


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("base", help="make (or improve) a quad base mesh from a triangle/quad mesh file",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("input", metavar="INPUT", help="STL, OBJ or PLY (triangles, mixed, or quads to improve)")
    p.add_argument("--field", choices=("principal", "arap", "guide"), default="principal",
                   help="direction field: principal curvature (needed for CB), ARAP distortion (smaller holes), "
                        "or a guide vector (default: principal)")
    p.add_argument("--faces", type=bounded_int("--faces", 4, 200000), default=400, help="target number of quads (default 400)")
    p.add_argument("--guide", type=_guide, default=None, metavar="X,Y,Z", help="guide direction for --field guide")
    p.add_argument("--target", choices=("orthogonal", "principal"), default=None,
                   help="net to optimise towards (default: principal for --field principal, else orthogonal)")
    p.add_argument("--iterations", type=bounded_int("--iterations", 0, 100000), default=30, help="optimisation iterations (0: none)")
    p.add_argument("--denoise", type=_denoise, default="auto", metavar="auto|MM",
                   help="smooth a noisy (scanned) reference over this length; auto detects noise")
    p.add_argument("--max-distortion", type=bounded_float("--max-distortion", 1.0, 1e3, zero=True), default=2.5,
                   metavar="X",
                   help="cut the surface open (from its boundary to where the Gauss curvature sits) while its "
                        "ARAP map to the plane expands more than X (default 2.5; 0: never)")
    p.add_argument("--max-unfolding-expansion", type=bounded_float("--max-unfolding-expansion", 1.0, 1e3, zero=True),
                   default=1.5, metavar="X",
                   help="closed genus-0 surfaces and rings: more cuts of the quad mesh while the cut-open "
                        "quad mesh's ARAP map expands more than X (default 1.5; 0: never)")
    p.add_argument("--boundary", choices=("lattice", "rectangle"), default="lattice",
                   help="lattice: every grid cell on the surface (stepped edge); rectangle: the largest "
                        "structured grid (4 corners, smaller coverage)")
    p.add_argument("--seams", choices=("close", "open"), default=None,
                   help="close: a seamless lattice, watertight across the cuts (default); open: one chart, the "
                        "cuts stay open slits (default with --boundary rectangle)")
    p.add_argument("--singularities", choices=("slits", "vertices"), default="slits",
                   help="slits: singularities of the field end open slits, every vertex regular (default); "
                        "vertices: watertight, singularities become irregular vertices (valence 3, 5, ...)")
    p.add_argument("--for", dest="kind", choices=("B", "CB", "C"), default=None,
                   help="the kirigami type the mesh is for: CB needs a 2-colourable mesh with even valences across "
                        "seams and cuts, C a principal net; other seam and singularity layouts are tried, and "
                        "nothing is written when none serves it")
    p.add_argument("--reference", default=None, metavar="REF", help="reference surface when improving a quad mesh")
    p.add_argument("--report", default=None, metavar="JSON", help="write the quality report here")
    p.add_argument("--out", required=True, metavar="B.obj", help="output quad mesh (OBJ)")
    add_units_argument(p)
    p.set_defaults(run=run)


def run(args) -> int:
    import json
    import shlex
    from dataclasses import replace
    from pathlib import Path

    from ..errors import DesignError, ExportError
    from ..io.atomic import check_writable, write_text
    from ..io.obj import write_obj
    from ..io.trimesh_reader import read_tri_surface
    from ..io.load import read_quad_design, read_tri_design_repaired, scaled_mesh
    from ..kinds.kind_check import base_mesh_for_kind, needs_checkerboard
    from ..basemesh.remesh import TARGET_OF_FIELD, BaseMeshOptions, generate_base_mesh, improve_quad_mesh
    from ..scale import warn_implausible_size
    from .options import UNITS

    out = Path(args.out)
    if out.suffix.lower() != ".obj":
        raise DesignError(f"--out {out}: the base mesh is written as OBJ; give a .obj path")
    check_writable(out)                          # before the work, not after it
    if args.report:
        check_writable(args.report)
    for target in filter(None, (args.out, args.report)):
        if Path(target).resolve() in {Path(p).resolve() for p in filter(None, (args.input, args.reference))}:
            raise ExportError(f"{target}: would overwrite the input; choose another output file")
    units = UNITS[args.units]
    if args.faces < 4:
        raise DesignError(f"--faces {args.faces}: need at least 4 quads")
    if args.field == "guide" and args.guide is not None and not any(args.guide):
        raise DesignError("--guide 0,0,0: the guide vector must not be zero")
    quads = read_quad_design(Path(args.input))
    if quads is not None:
        mesh = scaled_mesh(quads[0], units)
        warn_implausible_size(mesh.vertices, str(args.input))
        reference = scaled_mesh(read_tri_surface(args.reference), units) if args.reference else None
        result = improve_quad_mesh(mesh, reference, target=args.target or TARGET_OF_FIELD[args.field],
                                   iterations=args.iterations)
    else:
        surface, repairs = read_tri_design_repaired(args.input, units)
        warn_implausible_size(surface.vertices, str(args.input))
        options = BaseMeshOptions(field=args.field, faces=args.faces, guide=args.guide, target=args.target,
                                  iterations=args.iterations, denoise=args.denoise, max_distortion=args.max_distortion,
                                  max_unfolding_expansion=args.max_unfolding_expansion or None,
                                  boundary=args.boundary, seams=args.seams, singularities=args.singularities,
                                  checkerboard=needs_checkerboard(args.kind))
        result = base_mesh_for_kind(surface, options, args.kind) if args.kind else generate_base_mesh(surface, options)
        if repairs:
            result = replace(result, notes=tuple(repairs) + tuple(result.notes))
    if quads is not None and args.kind:
        from ..kinds.kind_check import kind_problem

        problem = kind_problem(result.mesh, result.cuts, args.kind)
        if problem:
            raise DesignError(f"{args.input}: the improved quad mesh does not serve {args.kind} kirigami: {problem}")
    report = result.report()
    report["input"] = str(args.input)
    header = f"kirigami-fab base mesh from {Path(args.input).name}\n{result.quality.summary()}"
    if result.cuts:
        header += (f"\n{len(result.cuts)} cut polyline(s) as 'l' lines: closed in M, open in the unfolding "
                   "(kirigami-fab solve reads them)")
    write_obj(out, result.mesh.vertices, result.mesh.faces, header=header, polylines=result.cuts)
    if args.report:
        write_text(args.report, json.dumps(report, indent=2, allow_nan=True) + "\n")
    print(f"{out}: {result.quality.summary()}")
    for note in result.notes:
        print(f"  note: {note}")
    surface_file = args.input if quads is None else args.reference
    if surface_file:                 # solve knows only the quads: name the surface Pr-Err is measured on
        unit_flag = f" --reference-units {args.units}" if args.units != "mm" else ""   # the OBJ is in mm
        kind = f" --type {args.kind}" if args.kind else ""
        print(f"  next: kirigami-fab solve {shlex.quote(str(out))} --reference {shlex.quote(str(surface_file))}"
              f"{unit_flag}{kind} --out DIR")
    return 0
