"""Helpers for the frozen dataclasses over read-only arrays."""
from __future__ import annotations

import numpy as np


def frozen_array(values, dtype=None) -> np.ndarray:
    """A read-only copy of ``values`` (a view stays writable only through its base, which we own)."""
    array = np.array(values, dtype=dtype, copy=True)
    array.flags.writeable = False
    return array
