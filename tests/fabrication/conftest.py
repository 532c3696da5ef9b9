"""Shared fixtures of the fabrication tests: exact flat-grid kirigami and materials."""
from __future__ import annotations

import pytest

from kirigami_fab.fabrication import load_material
from kirigami_fab.testing import flat_box_kirigami


@pytest.fixture(scope="session")
def box3():
    return flat_box_kirigami(3, 3, kind="B")


@pytest.fixture(scope="session")
def cb3():
    return flat_box_kirigami(3, 3, kind="CB")


@pytest.fixture(scope="session")
def paper():
    return load_material("paper300gsm")


@pytest.fixture(scope="session")
def plywood():
    return load_material("plywood1.5")


