"""The reference of a noisy scan keeps its shape; CAD facets are not taken for noise."""
from __future__ import annotations

import numpy as np

from kirigami_fab.mesh.denoise import coplanar_edge_share, is_faceted, scan_reference
from kirigami_fab.mesh.proximity import as_proximity
from kirigami_fab.basemesh.remesh import generate_base_mesh
from kirigami_fab.mesh.trisurface import smooth_surface
from kirigami_fab.tolerances import DEFAULT_TOLERANCES


def _surface_error(points, surface) -> float:
    """Largest distance of ``points`` to ``surface``, over its bounding-box diagonal (Pr-Err)."""
    ref = as_proximity((np.asarray(surface.vertices), np.asarray(surface.faces)))
    return float(ref.closest(np.asarray(points))[1].max() / ref.bbox_diagonal)


def _radial_offset(vertices) -> np.ndarray:
    return np.linalg.norm(np.asarray(vertices), axis=1) - 100.0


def test_scan_reference_keeps_the_sphere_radius(make_sample):
    noisy = make_sample("noisy_cap")
    sigma = 0.003 * float(np.ptp(noisy.vertices, axis=0).max())
    reference = _radial_offset(scan_reference(noisy, 30.0).vertices)
    first_order = _radial_offset(smooth_surface(noisy, 30.0, keep_shape=True).vertices)
    assert abs(np.median(reference)) < 0.25 * abs(np.median(first_order)), (reference.mean(), first_order.mean())
    assert abs(np.median(reference)) < 0.2 * sigma
    assert reference.std() < 0.6 * _radial_offset(noisy.vertices).std()     # the noise is gone


def test_base_vertices_of_a_noisy_scan_stay_on_the_scan(make_base, make_sample):
    """Pr-Err against the scan itself (what the corpus measures) within the solver's tolerance.

    The first-order shape-keeping smoothing sank this cap by 1.3 mm (2 x the noise): 9.1e-3.
    """
    result = make_base("noisy_cap", "principal", 200)
    assert result.denoised > 0
    error = _surface_error(result.mesh.vertices, make_sample("noisy_cap"))
    assert error < DEFAULT_TOLERANCES.surface_err_max, error
    assert abs(_radial_offset(result.mesh.vertices).mean()) < 0.4


def test_a_cad_tessellation_is_not_denoised(make_sample):
    part = make_sample("cad_revolve")
    assert coplanar_edge_share(part) > 0.5 and is_faceted(part)
    assert not is_faceted(make_sample("noisy_cap"))
    result = generate_base_mesh(part, faces=200)
    assert result.denoised == 0.0 and not any("noise" in note for note in result.notes)
    assert _surface_error(result.mesh.vertices, part) < 1e-3


def test_noise_free_reference_smooths_a_scan_as_the_generator_does(make_sample):
    """What ``solve B.obj --reference scan.stl`` stays on: the scan smoothed (with a note), a clean surface as it is."""
    from kirigami_fab.basemesh.remesh import noise_free_reference

    noisy = make_sample("noisy_cap")
    reference, note = noise_free_reference(noisy, 15.0)
    assert note is not None and "smoothed over 30 mm" in note
    assert _radial_offset(reference.vertices).std() < 0.6 * _radial_offset(noisy.vertices).std()
    clean = make_sample("cad_revolve")
    same, none = noise_free_reference(clean, 15.0)
    assert none is None and same is clean
