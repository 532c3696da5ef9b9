"""Seam transitions that keep the checkerboard colours of the lattice cells (CB and C base meshes)."""
from __future__ import annotations

import itertools

import numpy as np
import pytest

from kirigami_fab.mesh.seamless import LATTICE_OFFSETS, ROTATIONS, checkerboard_parity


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
