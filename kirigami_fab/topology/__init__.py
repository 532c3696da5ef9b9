"""Kirigami topology: the faces of M / M-bar, closing pairs G, fold and cut edges."""
from .model import FACE_KINDS, KirigamiTopology
from .boxes import KINDS, build_topology

__all__ = ["FACE_KINDS", "KINDS", "KirigamiTopology", "build_topology"]
