"""Exception tree. Every error subclasses a builtin so callers can catch either."""


class KirigamiError(Exception):
    """Base class of all kirigami_fab errors."""


class DesignError(KirigamiError, ValueError):
    """The input design (mesh, surface, parameters) is unusable; the message says where."""


class MaterialError(KirigamiError, ValueError):
    """A material preset is missing or invalid; the message names the key."""


class SolverError(KirigamiError, RuntimeError):
    """The optimisation could not run (not: did not converge, which is reported in the result)."""


class ExportError(KirigamiError, OSError):
    """An output could not be written."""


class ComputationError(KirigamiError, ArithmeticError):
    """A computation failed on input the readers accepted (a numerical or geometric step broke).

    Raised by :func:`kirigami_fab.boundary.error_boundary`, which the CLI and the FreeCAD
    workbench put around every command: the message names the input and the failing step in
    one line. Seeing one means a validation at the boundary is missing; please report it.
    """
