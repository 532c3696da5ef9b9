"""kirigami_fab: freeform quad-based box kirigami (Jiang et al. 2020) from design to laser sheets."""
from .errors import DesignError, ExportError, KirigamiError, MaterialError, SolverError
from .io.obj import read_quad_obj, write_obj
from .mesh.quadmesh import QuadMesh
from .mesh.surfaces import DEFAULT_SURFACE, DesignSurface, parse_surface
from .result import KirigamiResult, Metrics
from .pipeline import build_problem, solve
from .solver.options import LMOptions, SolveOptions
from .tolerances import DEFAULT_TOLERANCES, Tolerances
from .kinds import build_topology
from .topology import KirigamiTopology

__all__ = [
    "DEFAULT_SURFACE", "DEFAULT_TOLERANCES", "DesignError", "DesignSurface", "ExportError", "KirigamiError",
    "KirigamiResult", "KirigamiTopology", "LMOptions", "MaterialError", "Metrics", "QuadMesh", "SolveOptions",
    "SolverError", "Tolerances", "build_problem", "build_topology", "parse_surface", "read_quad_obj", "solve",
    "write_obj",
]
__version__ = "0.1.0"
