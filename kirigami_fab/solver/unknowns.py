"""Unknowns addressed by name: each name is an (count, dim) block of the vector x."""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np


@dataclass(frozen=True)
class Unknowns:
    """Layout of the unknown vector, e.g. ``Unknowns((("M", n, 3), ("Mbar", V, 2)))``."""

    blocks: tuple[tuple[str, int, int], ...]

    @cached_property
    def _offsets(self) -> dict[str, tuple[int, int, int]]:
        out, offset = {}, 0
        for name, count, dim in self.blocks:
            out[name] = (offset, count, dim)
            offset += count * dim
        return out

    @property
    def size(self) -> int:
        return sum(count * dim for _, count, dim in self.blocks)

    @cached_property
    def points(self) -> np.ndarray:
        """(size,) the point each unknown is a coordinate of, numbered over all blocks (read-only)."""
        counts = np.array([count for _, count, _ in self.blocks], dtype=np.int64)
        first = np.concatenate([[0], np.cumsum(counts)[:-1]])
        out = np.concatenate([start + np.repeat(np.arange(count), dim)
                              for start, (_, count, dim) in zip(first, self.blocks, strict=True)]) \
            if self.blocks else np.zeros(0, dtype=np.int64)
        out.flags.writeable = False
        return out

    def view(self, x: np.ndarray, name: str) -> np.ndarray:
        """(count, dim) view of block ``name`` in x."""
        offset, count, dim = self._offsets[name]
        return x[offset:offset + count * dim].reshape(count, dim)

    def columns(self, name: str, items: np.ndarray) -> np.ndarray:
        """(k, dim) column indices of the given items of block ``name``."""
        offset, _, dim = self._offsets[name]
        return offset + np.asarray(items, dtype=np.int64)[..., None] * dim + np.arange(dim)

    def pack(self, **arrays) -> np.ndarray:
        x = np.zeros(self.size)
        for name, value in arrays.items():
            self.view(x, name)[...] = np.asarray(value).reshape(self.view(x, name).shape)
        return x


def kirigami_unknowns(topology, classes: np.ndarray) -> Unknowns:
    """The solver's unknowns: "M" one 3D point per closing class, "Mbar" one 2D point per vertex."""
    return Unknowns((("M", int(np.max(classes)) + 1, 3), ("Mbar", topology.n_vertices, 2)))
