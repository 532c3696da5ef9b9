"""Seam transitions that keep the checkerboard colours of the lattice cells (CB and C base meshes)."""
from __future__ import annotations

import itertools

import numpy as np
import pytest

from kirigami_fab.basemesh.seamless import LATTICE_OFFSETS, ROTATIONS, checkerboard_parity


@pytest.mark.parametrize("offset", LATTICE_OFFSETS)
def test_translations_of_the_parity_keep_the_colours_and_the_others_swap_them(offset):
    k = np.array(list(itertools.product(range(-3, 4), repeat=2)), dtype=float)
    centres = np.asarray(offset) + 0.5 + k                      # cell centres, colour: parity of k's sum

    def colour(points):
        cell = np.rint(points - np.asarray(offset) - 0.5)
        assert np.allclose(cell, points - np.asarray(offset) - 0.5)   # the transition maps cells to cells
        return np.mod(cell.sum(axis=1), 2).astype(int)

    for s in range(4):
        parity = int(checkerboard_parity(np.array([s]), offset)[0])
        for t in itertools.product(range(-2, 3), repeat=2):
            moved = centres @ ROTATIONS[s].T + np.asarray(t, float)
            kept = np.array_equal(colour(moved), colour(centres))
            assert kept == ((t[0] + t[1]) % 2 == parity), (s, t)


@pytest.mark.parametrize("checkerboard", [False, True])
def test_the_watertight_lattice_of_a_closed_torus_keeps_its_colours_across_the_seams(checkerboard):
    """The closed torus's seamless lattice (seams around both handles, cuts to open it): with
    ``checkerboard`` its faces can be 2-coloured with even valences as M will be (seams and cuts closed).
    Without it (as before) a seam's translation swapped the colours."""
    from kirigami_fab.kinds.kind_check import kind_problem
    from kirigami_fab.mesh import samples
    from kirigami_fab.basemesh.remesh import generate_base_mesh

    result = generate_base_mesh(samples.closed_torus(), faces=200, checkerboard=checkerboard)
    assert result.options.seams == "close" and result.cuts and not result.mesh.boundary_edges.any()
    problem = kind_problem(result.mesh, result.cuts, "CB")
    if checkerboard:
        assert problem is None
    else:
        assert "checkerboard" in problem
