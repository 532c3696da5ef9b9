"""External programs the read-back tests use: a failure in CI when missing, a skip elsewhere."""
from __future__ import annotations

import os
import shutil

import pytest


def required_tool(name: str, install: str) -> str:
    """The path of program ``name``; ``install`` says how scripts/setup.sh provides it."""
    exe = shutil.which(name)
    if exe is None:
        if os.environ.get("CI"):
            pytest.fail(f"{name} is missing; {install}")
        pytest.skip(f"{name} is not installed; {install}")
    return exe
