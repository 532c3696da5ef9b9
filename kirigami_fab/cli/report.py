"""``kirigami-fab report DIR [--sheets EXPORT_DIR | --material NAME] [--out FILE]``.

Writes report.html (one self-contained page: 3D model with the fold slider, metrics, faces at
fault, sheets, assembly guide) for a folder solved earlier. With ``--sheets`` the page shows the
sheets of an earlier ``kirigami-fab export`` of that folder: they are laid out again with the
material options in its manifest.json, and must come out as that export's (same sheets, parts
and cut length). With ``--material`` the sheets are laid out for that preset instead.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..errors import DesignError, KirigamiError
from ..fabrication import load_material
from ..io.report_html import REPORT_HTML, write_report_html
from ..io.solved import read_solved


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("report", help="write report.html (open it in a browser) for a solved folder",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("folder", metavar="DIR", help="solved folder (from `kirigami-fab solve`)")
    group = p.add_mutually_exclusive_group()
    group.add_argument("--sheets", metavar="EXPORT_DIR", help="show the sheets of this export of DIR")
    group.add_argument("--material", metavar="NAME|PATH.toml", help="lay out and show sheets for this material")
    p.add_argument("--out", metavar="FILE", help="where to write the page (default DIR/report.html)")
    p.set_defaults(run=run)


def _material_of_manifest(manifest: dict, where: Path):
    entry = manifest.get("material") or {}
    try:
        material = load_material(entry["name"])
    except KeyError:
        raise DesignError(f"{where}: no material name in the manifest") from None
    except KirigamiError as exc:
        raise DesignError(f"{where}: material {entry['name']!r} of the manifest is not a preset ({exc}); "
                          "give it with --material PATH.toml") from None
    bed = entry.get("bed_mm") or [material.layout.bed_width, material.layout.bed_height]
    layout = {"bed_width": float(bed[0]), "bed_height": float(bed[1])}
    if "glue_tabs" in manifest.get("hinges", {}):
        layout["glue_tabs"] = bool(manifest["hinges"]["glue_tabs"])
    return material.with_options(kerf_compensation=entry.get("kerf_compensation", material.kerf_compensation),
                                 layout=layout)


def sheets_for(result, material, export_dir: Path | None = None):
    """(layout, manifest) of ``result`` for ``material``; with ``export_dir`` checked against its manifest."""
    from ..fabrication.sheets import build_layout       # shapely and the writers: only when laying out sheets
    from ..io.export import MANIFEST, job_estimate, make_manifest

    recorded = None
    if export_dir is not None:
        where = export_dir / MANIFEST
        try:
            recorded = json.loads(where.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise DesignError(f"{export_dir}: not an export folder (no {MANIFEST})") from None
        except json.JSONDecodeError as exc:
            raise DesignError(f"{where}: line {exc.lineno}: invalid JSON") from None
        material = _material_of_manifest(recorded, where)
    layout = build_layout(result, material)
    files = {s["index"]: s.get("files", []) for s in (recorded or {}).get("sheets", [])}
    sheets_info = [{"index": s.index, "files": files.get(s.index, []), "parts": s.part_names, **job_estimate(s)}
                   for s in layout.sheets]
    manifest = make_manifest(result, layout, sheets_info, tuple((recorded or {}).get("formats", ())), True)
    if recorded is not None:
        same = (len(manifest["sheets"]) == len(recorded.get("sheets", ())) and
                len(manifest["parts"]) == len(recorded.get("parts", ())) and
                abs(manifest["through_cut_length_mm"] - float(recorded.get("through_cut_length_mm", -1))) <= 1e-3)
        if not same:
            raise DesignError(f"{export_dir}: its sheets were not made from this solved folder "
                              f"({len(recorded.get('sheets', ()))} sheets, {recorded.get('through_cut_length_mm')} mm "
                              f"of cuts; laid out again: {len(manifest['sheets'])} sheets, "
                              f"{manifest['through_cut_length_mm']} mm)")
    return layout, manifest


def run(args) -> int:
    folder = Path(args.folder)
    result = read_solved(folder)
    layout = manifest = None
    if args.sheets:
        layout, manifest = sheets_for(result, None, Path(args.sheets))
    elif args.material:
        layout, manifest = sheets_for(result, load_material(args.material))
    out = Path(args.out) if args.out else folder / REPORT_HTML
    write_report_html(out, result, layout=layout, manifest=manifest, title=f"{folder.resolve().name}: {result.kind} kirigami")
    sheets = f", {len(layout.sheets)} sheet(s)" if layout is not None else ""
    print(f"{out}: {result.kind} kirigami, {result.topology.n_faces} faces{sheets}, "
          f"{'converged' if result.converged else 'NOT converged'}")
    return 0
