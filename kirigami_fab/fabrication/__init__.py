"""Fabrication layer: materials, cut/fold/label geometry, sheets, thick plates (writing files: ``io.export``)."""
from .materials import Material, list_materials, load_material
from .operations import Operation

__all__ = ["load_material", "list_materials", "Material", "Operation"]
