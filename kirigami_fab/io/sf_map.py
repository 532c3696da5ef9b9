"""Reading a per-face box-top size map s_f (``--sf FILE``)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import DesignError


def read_sf_file(path) -> np.ndarray:
    """One s_f per base face from a text file or a ``.npy`` array.

    In a text file the numbers are separated by white space, commas or lines; ``#`` starts a comment.
    """
    path = Path(path)
    try:
        if path.suffix == ".npy":
            return np.asarray(np.load(path, allow_pickle=False), dtype=np.float64).ravel()
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise DesignError(f"{path}: s_f map not found") from None
    except (OSError, ValueError) as exc:
        raise DesignError(f"{path}: cannot read the s_f map ({exc})") from None
    values = []
    for number, line in enumerate(text.splitlines(), 1):
        line = line.split("#", 1)[0].replace(",", " ")
        for item in line.split():
            try:
                values.append(float(item))
            except ValueError:
                raise DesignError(f"{path}: line {number}: {item!r} is not a number") from None
    return np.array(values)
