"""report.html in real headless Chromium (Debian's ``chromium``; skipped when it is absent).

The page runs with no network (every host name resolves to nothing) and WebGL in software
(SwiftShader). Checks: the script drew the model (status and canvas in the DOM, its own
read-back of the fold path), the screenshot shows a model, and the page asks for nothing.
"""
from __future__ import annotations

import json
import re

import numpy as np
import pytest
from PIL import Image

from kirigami_fab.fold_path import FoldPath
from kirigami_fab.io.report_html import write_report_html
from kirigami_fab.io.solved import write_solved
from kirigami_fab.testing import flat_box_kirigami
from report_helpers import chromium_path, faulty_kirigami, page_requests, run_chromium

BACKGROUND = np.array([0xF4, 0xF6, 0xF8])      # the 3D view's clear colour (report_app.js)


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    chromium_path()
    from kirigami_fab.mesh.surfaces import parse_surface
    from kirigami_fab import solve

    folder = tmp_path_factory.mktemp("page")
    result = solve(parse_surface("enneper:n=6"), "B")
    write_solved(result, folder, preview=False)
    return result, folder


def body_attributes(dom: str) -> dict:
    tag = re.search(r"<body([^>]*)>", dom).group(1)
    return dict(re.findall(r'([\w-]+)="([^"]*)"', tag))


def selftest(dom: str) -> dict:
    return json.loads(re.search(r'<pre id="selftest"[^>]*>(.*?)</pre>', dom, re.S).group(1))


def screenshot(url, work, name) -> np.ndarray:
    shot = work / name
    run_chromium(url, work, screenshot=shot, size=(900, 700))
    return np.asarray(Image.open(shot).convert("RGB")).astype(np.int64)


def model_pixels(image: np.ndarray) -> np.ndarray:
    return np.abs(image - BACKGROUND).sum(axis=2) > 24


def test_script_ran_and_drew_the_model(page, tmp_path):
    result, folder = page
    dom = run_chromium((folder / "report.html").as_uri(), tmp_path)
    body = body_attributes(dom)
    assert body.get("data-status") == "drawn", body.get("data-error", dom[-2000:])
    assert body["data-faces"] == str(result.topology.n_faces) and float(body["data-t"]) == 1.0
    assert re.search(r'<div id="viewer">.*?<canvas[^>]*width="\d+"', dom, re.S)
    # the page's own evaluation of the fold path: the end states and a point half-way
    test = selftest(dom)
    size = float(np.ptp(result.M, axis=0).max())
    assert test["dev_flat"] <= 1e-10 * size and test["dev_folded"] <= 1e-10 * size
    expected = FoldPath.from_result(result).vertices(test["probe_t"])[test["probe_vertices"]]
    np.testing.assert_allclose(test["probe"], expected, rtol=0, atol=1e-9 * size)


def test_play_folds_from_flat_to_folded(page, tmp_path):
    _, folder = page
    # headless Chromium with a virtual-time budget sometimes stops producing animation frames before
    # the budget ends (seen once in a clean-clone CI run: t = 0.73): up to three runs, same assertion
    for _ in range(3):
        dom = run_chromium((folder / "report.html").as_uri() + "#t=0&play=0.5", tmp_path, budget_ms=15000)
        body = body_attributes(dom)
        if body.get("data-played") == "1":
            break
    assert body.get("data-played") == "1" and float(body["data-t"]) == 1.0, body
    assert re.search(r'<span id="t-value">1.00</span>', dom)


def test_metrics_shown_equal_report_json(page, tmp_path):
    _, folder = page
    dom = run_chromium((folder / "report.html").as_uri(), tmp_path)
    report = json.loads((folder / "report.json").read_text())
    cells = {k: json.loads(v.replace("&quot;", '"')) for k, v in re.findall(r'data-key="([\w.]+)" data-value="([^"]*)"', dom)}
    expected = {"converged": report["converged"], "iterations": report["iterations"], "seconds": report["seconds"],
                "type": report["type"], **{f"metrics.{k}": v for k, v in report["metrics"].items()}}
    assert cells == expected


def test_screenshot_shows_the_model_and_it_folds(page, tmp_path):
    _, folder = page
    url = (folder / "report.html").as_uri()
    folded = screenshot(url + "#view=3d&t=1", tmp_path, "t1.png")
    flat = screenshot(url + "#view=3d&t=0", tmp_path, "t0.png")
    for image in (folded, flat):
        mask = model_pixels(image)
        assert 0.05 < mask.mean() < 0.9                               # a model, not a blank or full frame
        ys, xs = np.nonzero(mask)
        assert abs(xs.mean() / image.shape[1] - 0.5) < 0.2 and abs(ys.mean() / image.shape[0] - 0.5) < 0.2
        assert len(np.unique(image[mask].reshape(-1, 3), axis=0)) > 100   # shaded and coloured faces
    assert (np.abs(folded - flat).sum(axis=2) > 24).mean() > 0.05     # the slider moved the model


def test_faces_at_fault_are_red_in_3d(tmp_path):
    chromium_path()
    bad, _ = faulty_kirigami()
    good = flat_box_kirigami(3, 3)
    red = {}
    for name, result in (("bad", bad), ("good", good)):
        path = write_report_html(tmp_path / f"{name}.html", result)
        image = screenshot(path.as_uri() + "#view=3d&t=1", tmp_path, f"{name}.png")
        red[name] = int(((image[..., 0] > 180) & (image[..., 1] < 70) & (image[..., 2] < 70)).sum())
    assert red["good"] == 0 and red["bad"] > 50


def test_page_makes_no_request(page, tmp_path):
    _, folder = page
    log = tmp_path / "net.json"
    dom = run_chromium((folder / "report.html").as_uri() + "#t=0.5", tmp_path, net_log=log)
    assert body_attributes(dom).get("data-status") == "drawn"
    assert [(u, i) for u, i in page_requests(log) if not u.startswith(("file:", "data:"))] == []
    # the check sees a page's request (this one is refused by the resolver rule: nothing leaves)
    control = tmp_path / "control.html"
    control.write_text('<!DOCTYPE html><img src="http://kirigami-fab.invalid/pixel.png">', encoding="utf-8")
    control_log = tmp_path / "control.json"
    run_chromium(control.as_uri(), tmp_path, net_log=control_log, budget_ms=2000)
    assert any(u.startswith("http://kirigami-fab.invalid/") for u, _ in page_requests(control_log))
