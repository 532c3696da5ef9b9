"""The polish of C (pipeline.polish): a steady descent of the L-Err is not cut short."""
import json
from pathlib import Path

import numpy as np
import pytest

from kirigami_fab.cli.main import main


def _write_noisy_scan(path: Path, P: np.ndarray, quads: np.ndarray, merge: bool = False) -> None:
    """The grid's quads split into triangles, 0.3 % noise along the normals, 200 mm wide, as OBJ."""
    import trimesh

    mesh = trimesh.Trimesh(P, np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]]), process=True)
    if merge:
        mesh.merge_vertices()
    P = np.array(mesh.vertices)
    P = P + 0.003 * np.random.default_rng(0).standard_normal(len(P))[:, None] * mesh.vertex_normals
    P = (P - P.mean(axis=0)) * (200.0 / np.ptp(P, axis=0).max())
    lines = [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in P]
    lines += ["f " + " ".join(str(k + 1) for k in f) for f in np.asarray(mesh.faces)]
    path.write_text("\n".join(lines) + "\n")


def _solve_c(base_name: str, reference: Path, out: Path) -> dict:
    """``kirigami-fab solve`` of a stored base mesh as C against ``reference``; its report.json."""
    base = Path(__file__).parent.parent / "data" / "meshes" / base_name
    main(["solve", str(base), "--reference", str(reference), "--type", "C", "--out", str(out), "--no-preview",
          "--quiet"])
    return json.loads((out / "report.json").read_text())


def _noisy_saddle_scan(path: Path) -> None:
    """z = 0.3 (x^2 - 0.6 y^2) sampled as 48 x 48 x 2 triangles, 0.3 % normal noise, 200 mm wide."""
    n = 48
    u, v = np.meshgrid(np.linspace(-1, 1, n + 1), np.linspace(-1, 1, n + 1), indexing="xy")
    P = np.stack([u, v, 0.3 * (u * u - 0.6 * v * v)], -1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    a = (i * (n + 1) + j).ravel()
    _write_noisy_scan(path, P / np.ptp(P, axis=0).max(), np.stack([a, a + 1, a + n + 2, a + n + 1], -1))


@pytest.mark.slow
def test_c_polishes_on_while_the_edge_length_error_still_falls(tmp_path):
    # ten re-centred rounds leave L-Err 4e-5 here, falling by ~10 % a round; it converges at round 30
    reference = tmp_path / "saddle_scan.obj"
    _noisy_saddle_scan(reference)
    report = _solve_c("saddle_scan_principal_C.obj", reference, tmp_path / "out")
    assert report["metrics"]["l_err"] <= 1e-5
    assert report["metrics"]["planarity_max"] <= 1e-3
    assert report["converged"], report.get("failed")


def _noisy_cap_scan(path: Path) -> None:
    """A sphere cap (latitudes 0.5..1.45 rad) sampled as 48 x 48 x 2 triangles, 0.3 % normal noise, 200 mm wide."""
    n = 48
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, n + 1), np.linspace(0.5, 1.45, n + 1), indexing="xy")
    P = np.stack([np.cos(v) * np.cos(u), np.cos(v) * np.sin(u), np.sin(v) + 0 * u], -1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="xy")
    a = (j * (n + 1) + i).ravel()
    _write_noisy_scan(path, P / np.ptp(P, axis=0).max(), np.stack([a, a + 1, a + n + 2, a + n + 1], -1), merge=True)


@pytest.mark.slow
def test_c_polish_keeps_the_base_on_the_reference(tmp_path):
    # the decaying re-centred rounds let the base drift off the noisy cap (Pr-Err 7.6e-3 with L-Err 9e-7)
    reference = tmp_path / "cap_scan.obj"
    _noisy_cap_scan(reference)
    report = _solve_c("cap_scan_principal_C.obj", reference, tmp_path / "out")
    assert report["metrics"]["surface_err_max"] <= 5e-3
    assert report["converged"], report.get("failed")
