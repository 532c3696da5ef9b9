"""The kinds of box kirigami, one module each, registered in :mod:`.registry` when imported.

A new kind is one new module here defining and registering its :class:`KindSpec` (see
docs/architecture.md); the CLI, the workbench and the solve pipeline read it from the registry.
"""
import importlib
import pkgutil

from .needs import KindWarning
from .registry import (COMMON_DEFAULTS, BaseNeeds, BlockInputs, KindSpec, SolverDefaults, all_kinds,
                       build_topology, defaults_help, get_kind, kind_names, register)

for _module in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
    importlib.import_module(f"{__name__}.{_module.name}")

__all__ = ["COMMON_DEFAULTS", "BaseNeeds", "BlockInputs", "KindSpec", "KindWarning", "SolverDefaults", "all_kinds",
           "build_topology", "defaults_help", "get_kind", "kind_names", "register"]
