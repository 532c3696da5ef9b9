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
