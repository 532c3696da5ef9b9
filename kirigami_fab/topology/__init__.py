"""Kirigami topology: the faces of M / M-bar, closing pairs G, fold and cut edges.

Any kind by name: :func:`kirigami_fab.kinds.build_topology`.
"""
from .boxes import box_topology, checkerboard_boxes
from .model import FACE_KINDS, KirigamiTopology

__all__ = ["FACE_KINDS", "KirigamiTopology", "box_topology", "checkerboard_boxes"]
