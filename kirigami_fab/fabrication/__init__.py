"""Fabrication layer: materials, cut/fold/label geometry, sheets, and the export of laser files."""
from .export import export_sheets
from .materials import Material, list_materials, load_material
from .operations import Operation

__all__ = ["export_sheets", "load_material", "list_materials", "Material", "Operation"]
