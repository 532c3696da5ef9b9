"""The DXF files read by FreeCAD's own DXF importer (a third reader, next to ezdxf and dxfgrabber):
per layer, lengths equal the manifest, cut loops come back as closed wires, extents as the header's."""
from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest
from external_tools import required_tool

from kirigami_fab.io.export import export_sheets
from kirigami_fab.fabrication.materials import load_material
from kirigami_fab.fabrication.operations import CUT_ORDER, OPERATIONS, Operation
from kirigami_fab.testing import flat_box_kirigami

pytestmark = pytest.mark.freecad
SCRIPT = Path(__file__).with_name("fc_read_dxf.py")


def _freecadcmd():
    return required_tool("freecadcmd", "`bash scripts/setup.sh --freecad` installs Debian's FreeCAD")


@pytest.mark.parametrize("material", ["plywood1.5", "paper300gsm"])
def test_freecad_imports_every_layer_with_the_manifest_lengths_and_closed_loops(material, tmp_path):
    exe = _freecadcmd()
    out = tmp_path / "out"
    manifest = export_sheets(flat_box_kirigami(2, 2, kind="B"), load_material(material), out,
                             formats="dxf,dxf-r12", reproducible=True, preview=False)
    files = sorted(str(p) for p in out.glob("sheet-*.dxf"))
    home = tmp_path / "freecad-home"         # FreeCAD keeps its preferences here, not in the user's
    home.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env.update(HOME=str(home), FREECAD_USER_HOME=str(home), FREECAD_USER_DATA=str(home),
               KIRIGAMI_DXF_IN=os.pathsep.join(files), KIRIGAMI_JSON_OUT=str(tmp_path / "fc.json"))
    proc = subprocess.run([exe, str(SCRIPT)], env=env, cwd=str(tmp_path), capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    read = json.loads((tmp_path / "fc.json").read_text())
    assert len(read) == 2 * len(manifest["sheets"])            # R2010 and R12 of every sheet
    for info in manifest["sheets"]:
        for suffix in ("dxf", "r12.dxf"):
            layers = read[str(out / f"sheet-{info['index']:02d}.{suffix}")]
            expected = {OPERATIONS[op].layer for op in CUT_ORDER
                        if op is Operation.REFERENCE or OPERATIONS[op].layer in info["lengths_mm"]}
            assert set(layers) == expected
            for name, length in info["lengths_mm"].items():
                assert layers[name]["length"] == pytest.approx(length, abs=0.01), (suffix, name)
            outer = layers["CUT_OUTER"]
            assert outer["wires"] >= 1 and outer["closed_wires"] == outer["wires"]     # every outline closes
            if "CUT_INNER" in layers:
                assert layers["CUT_INNER"]["closed_wires"] >= 1
            lo = [min(v["bbox"][i] for v in layers.values()) for i in (0, 1)]
            hi = [max(v["bbox"][i] for v in layers.values()) for i in (2, 3)]
            import ezdxf
            doc = ezdxf.readfile(out / f"sheet-{info['index']:02d}.dxf")
            assert lo == pytest.approx(doc.header["$EXTMIN"][:2], abs=1e-6)
            assert hi == pytest.approx(doc.header["$EXTMAX"][:2], abs=1e-6)
