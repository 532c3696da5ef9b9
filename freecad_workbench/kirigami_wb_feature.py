"""The parametric document objects of the workbench (application side; imports headless).

* ``Kirigami`` (Part::FeaturePython, proxy :class:`KirigamiFeature`): input a quad mesh, a
  Part face or shell (``Base``) or a built-in surface (``Surface``); ``execute`` runs
  :func:`kirigami_fab.solve` and shows M -- or, with ``Fold`` below 1, the sheet part-way
  along :class:`kirigami_fab.fold_path.FoldPath` -- as a compound of planar faces in the
  kirigami's face order. Metrics are read-only properties; non-convergence goes to the
  report view as a warning.
* ``Unfolding`` (Part::FeaturePython, proxy :class:`UnfoldingFeature`): the unfolding M-bar of
  a Kirigami laid flat in z = 0 (moved by its own Placement).

The solved result is kept in memory and, for save / re-open, inside the document as a
zipped solve folder (``SolvedData``, written and read by :mod:`kirigami_fab.io.solved`), so a
re-opened document folds and exports without solving again. It is re-solved only when an
input changes (the inputs' fingerprint is ``SolveKey``).

Proxy module and class names are part of the file format: do not rename them.
"""
from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
import zipfile

import FreeCAD
import numpy as np

from kirigami_fab import SolveOptions, solve
from kirigami_fab.boundary import error_boundary
from kirigami_fab.errors import KirigamiError
from kirigami_fab.fabrication.materials import DEFAULT_MATERIAL, list_materials
from kirigami_fab.fold_path import FoldPath
from kirigami_fab.io.solved import read_solved, write_solved
from kirigami_fab.kinds import all_kinds, defaults_help, get_kind, kind_names
from kirigami_fab.mesh.surfaces import DEFAULT_SURFACE as LIBRARY_SURFACE
from kirigami_fab.scale import solve_at_nominal_scale

GROUP_INPUT, GROUP_FOLD, GROUP_METRICS = "Kirigami", "Fold", "Metrics"
DEFAULT_SURFACE = f"{LIBRARY_SURFACE}:n=8"   # the library's default design, coarse enough to solve at once
BASE_MESH_MODES = ("auto", "principal", "grid")

# (property, type, Metrics field or result attribute, tooltip)
METRIC_PROPERTIES = (
    ("Converged", "App::PropertyBool", "converged", "all verification checks hold their tolerances"),
    ("FailedChecks", "App::PropertyString", "failed", "checks that did not hold (empty when converged)"),
    ("SolverIterations", "App::PropertyInteger", "iterations", "iterations the solver ran"),
    ("SolveSeconds", "App::PropertyFloat", "seconds", "solver wall time in seconds"),
    ("LErr", "App::PropertyFloat", "l_err", "relative L2 edge-length error between M and M-bar"),
    ("PlanarityMax", "App::PropertyFloat", "planarity_max", "max distance between face diagonals / mean edge"),
    ("PlanarityAvg", "App::PropertyFloat", "planarity_avg", "mean distance between face diagonals / mean edge"),
    ("SurfaceErrMax", "App::PropertyFloat", "surface_err_max", "max distance of base vertices to the design / bbox diagonal"),
    ("SurfaceErrAvg", "App::PropertyFloat", "surface_err_avg", "mean distance of base vertices to the design / bbox diagonal"),
    ("ClosureMax", "App::PropertyFloat", "closure_max", "max closing-pair distance / mean edge length"),
    ("FlippedFaces", "App::PropertyInteger", "flipped_faces", "faces of the unfolding with flipped orientation"),
    ("OverlappingPairs", "App::PropertyInteger", "overlapping_pairs", "overlapping face pairs in the unfolding"),
    ("CollidingPairs", "App::PropertyInteger", "colliding_pairs", "pairs of faces of the folded M that intersect"),
    ("CollisionDepthMax", "App::PropertyFloat", "collision_depth_max", "deepest penetration of such a pair / mean edge"),
    ("BoxHeightMin", "App::PropertyFloat", "box_height_min", "smallest box height / mean edge length"),
    ("BoxHeightMax", "App::PropertyFloat", "box_height_max", "largest box height / mean edge length"),
    ("FaceCount", "App::PropertyInteger", "n_faces", "faces of M (and of M-bar)"),
    ("VertexCount", "App::PropertyInteger", "n_vertices", "vertices of M (and of M-bar)"),
)


PARAMETERS = "User parameter:BaseApp/Preferences/Mod/KirigamiFab"


def default_surface() -> str:
    """The design of a new Kirigami without a selection.

    The user parameter DefaultSurface (Tools > Edit parameters >
    Preferences/Mod/KirigamiFab), else enneper:n=8.
    """
    return FreeCAD.ParamGet(PARAMETERS).GetString("DefaultSurface", DEFAULT_SURFACE) or DEFAULT_SURFACE


def material_names() -> list[str]:
    return list_materials()


def _add(obj, kind, name, group, tip, value=None, mode=0):
    if name not in obj.PropertiesList:
        obj.addProperty(kind, name, group, tip)
        if value is not None:
            setattr(obj, name, value)
    obj.setEditorMode(name, mode)


def is_kirigami(obj) -> bool:
    return obj is not None and isinstance(getattr(obj, "Proxy", None), KirigamiFeature)


def is_unfolding(obj) -> bool:
    return obj is not None and isinstance(getattr(obj, "Proxy", None), UnfoldingFeature)


class KirigamiFeature:
    """Proxy of a Kirigami object. See the module docstring."""

    TYPE = "KirigamiFab::Kirigami"

    def __init__(self, obj):
        obj.Proxy = self
        self.Type = self.TYPE
        self._result = None
        self._key = None
        self._path = None
        self._remeshed = None
        self.solve_count = 0
        self.ensure_properties(obj)

    # ---- properties ------------------------------------------------------------------------
    def ensure_properties(self, obj):
        """Add missing properties (new objects, and documents saved by older versions)."""
        _add(obj, "App::PropertyLinkSub", "Base", GROUP_INPUT,
             "quad mesh, Part face or shell of quads to turn into kirigami (empty: use Surface)")
        _add(obj, "App::PropertyString", "Surface", GROUP_INPUT,
             "built-in design surface NAME[:key=value,...] used when Base is empty, e.g. enneper:n=8",
             DEFAULT_SURFACE)
        _add(obj, "App::PropertyIntegerConstraint", "SamplesU", GROUP_INPUT,
             "faces along u when Base is one curved face", (8, 1, 500, 1))
        _add(obj, "App::PropertyIntegerConstraint", "SamplesV", GROUP_INPUT,
             "faces along v when Base is one curved face", (8, 1, 500, 1))
        _add(obj, "App::PropertyEnumeration", "BaseMesh", GROUP_INPUT,
             "one curved face or a mesh: auto remeshes along the principal curvature lines when the type needs a "
             "principal net (CB, C, support, ...; kirigami-fab base --field principal --for TYPE), else takes the "
             "face's parameter grid (SamplesU x SamplesV) or the mesh's quads; principal / grid force one")
        if not obj.getEnumerationsOfProperty("BaseMesh"):
            obj.BaseMesh = list(BASE_MESH_MODES)
            obj.BaseMesh = "auto"
        _add(obj, "App::PropertyIntegerConstraint", "BaseFaces", GROUP_INPUT,
             "target number of quads of a principal remeshing", (200, 4, 200000, 10))
        KINDS = kind_names()
        _add(obj, "App::PropertyEnumeration", "KirigamiType", GROUP_INPUT,
             "; ".join(f"{spec.name}: {spec.description}" for spec in all_kinds()))
        if list(obj.getEnumerationsOfProperty("KirigamiType")) != list(KINDS):
            current = obj.KirigamiType if obj.getEnumerationsOfProperty("KirigamiType") else "B"
            obj.KirigamiType = list(KINDS)            # documents saved with fewer kinds keep their choice
            obj.KirigamiType = current if current in KINDS else "B"
        _add(obj, "App::PropertyIntegerConstraint", "CheckerboardParity", GROUP_INPUT,
             f"{', '.join(s.name for s in all_kinds() if s.checkerboard)} only: which colour of the checkerboard "
             "carries the boxes (0 or 1)", (0, 0, 1, 1))
        _add(obj, "App::PropertyFloatConstraint", "TopSize", GROUP_INPUT,
             "box-top size factor s_f (top edge / face edge)", (0.5, 0.05, 0.95, 0.05))
        _add(obj, "App::PropertyFloat", "FairnessWeight", GROUP_INPUT,
             f"fairness weight w_fair (0: the type's default, {defaults_help('w_fair')})", 0.0)
        _add(obj, "App::PropertyIntegerConstraint", "Iterations", GROUP_INPUT,
             "maximum solver iterations (0: the solver's default)", (0, 0, 100000, 10))
        _add(obj, "App::PropertyEnumeration", "Material", GROUP_INPUT,
             "material preset for sheets and thick STEP plates (templates/materials)")
        names = material_names()
        if names and list(obj.getEnumerationsOfProperty("Material")) != names:
            current = obj.Material if obj.getEnumerationsOfProperty("Material") else DEFAULT_MATERIAL
            obj.Material = names
            obj.Material = current if current in names else (DEFAULT_MATERIAL if DEFAULT_MATERIAL in names else names[0])
        _add(obj, "App::PropertyFloatConstraint", "Fold", GROUP_FOLD,
             "0: the unfolding (M-bar) in place, 1: folded (M); between: the folding path", (1.0, 0.0, 1.0, 0.05))
        for name, kind, _, tip in METRIC_PROPERTIES:
            _add(obj, kind, name, GROUP_METRICS, tip, mode=1)
        _add(obj, "App::PropertyString", "SolveKey", GROUP_METRICS, "fingerprint of the solved inputs", mode=2)
        _add(obj, "App::PropertyFileIncluded", "SolvedData", GROUP_METRICS,
             "the solved kirigami (zipped solve folder) kept in the document", mode=2)
        _add(obj, "App::PropertyIntegerList", "FaceKinds", GROUP_METRICS,
             "kind of every face: 0 top, 1 side, 2 flat (for colours)", mode=2)

    # ---- inputs ----------------------------------------------------------------------------
    def design(self, obj):
        """(design, description) from Base / Surface (see :meth:`design_and_cuts`)."""
        return self.design_and_cuts(obj)[:2]

    def design_and_cuts(self, obj):
        """(design, description, cut polylines) from Base / Surface.

        kirigami_wb_shapes.remeshed_design when BaseMesh asks for principal remeshing (auto: the type
        needs a principal net) and Base is one curved face or a mesh, else design_from_inputs (no cuts).
        """
        import kirigami_wb_shapes
        from kirigami_fab.kinds.kind_check import needs_principal_net

        base, subs = (obj.Base[0], tuple(obj.Base[1])) if obj.Base else (None, ())
        mode = getattr(obj, "BaseMesh", "auto")
        principal = mode == "principal" or (mode == "auto" and needs_principal_net(obj.KirigamiType))
        if principal and kirigami_wb_shapes.remeshable(base, subs):
            key = (base.Name, subs, obj.KirigamiType, int(obj.BaseFaces), _input_fingerprint(base, subs))
            if self._remeshed is None or self._remeshed[0] != key:
                mesh, text, cuts, notes = kirigami_wb_shapes.remeshed_design(base, subs, obj.KirigamiType,
                                                                            int(obj.BaseFaces))
                for note in notes:
                    FreeCAD.Console.PrintMessage(f"{obj.Label}: {note}\n")
                self._remeshed = (key, (mesh, text, cuts))
            return self._remeshed[1]
        design, text = kirigami_wb_shapes.design_from_inputs(base, subs, obj.Surface, (obj.SamplesU, obj.SamplesV))
        return design, text, ()

    def solve_options(self, obj) -> dict:
        """The solve() options the properties set; the type's defaults (kirigami_fab.kinds) for the rest."""
        spec = get_kind(obj.KirigamiType)
        options = {}
        if obj.FairnessWeight > 0:
            options["w_fair"] = float(obj.FairnessWeight)
        if spec.user_top_size:                          # the others fix their own top size
            options["sf"] = float(obj.TopSize)
        if spec.checkerboard:
            options["cb_parity"] = int(obj.CheckerboardParity)
        if obj.Iterations > 0:
            options["iterations"] = int(obj.Iterations)
        return options

    def solve_key(self, obj, design, cuts=()) -> str:
        h = hashlib.sha1()
        for cut in cuts:
            h.update(repr([int(v) for v in cut]).encode())
        if hasattr(design, "vertices"):
            h.update(np.ascontiguousarray(design.vertices).tobytes())
            h.update(np.ascontiguousarray(design.faces).tobytes())
        else:
            h.update(repr((design.name, design.nu, design.nv, design.size, sorted(design.params.items()))).encode())
        h.update(repr((obj.KirigamiType, sorted(self.solve_options(obj).items()))).encode())
        return h.hexdigest()

    # ---- the solved result -----------------------------------------------------------------
    def result(self, obj):
        """The solved KirigamiResult of the current inputs: cached, restored from the document, or solved now."""
        design, _, cuts = self.design_and_cuts(obj)
        key = self.solve_key(obj, design, cuts)
        if self._result is not None and self._key == key:
            return self._result
        if key == obj.SolveKey and obj.SolvedData:
            restored = self._restore(obj)
            if restored is not None:
                self._result, self._key, self._path = restored, key, None
                self._set_kinds(obj, restored)
                return restored
        return self._solve(obj, design, key, cuts)

    def _solve(self, obj, design, key, cuts=()):
        progress = _status_bar_progress(obj.Label) if FreeCAD.GuiUp else None
        with error_boundary(obj.Label):           # one line in the report view, never a traceback
            result = solve_at_nominal_scale(solve, design, obj.KirigamiType,
                                            SolveOptions.from_settings(**self.solve_options(obj), cuts=cuts or None),
                                            progress=progress)
        self.solve_count += 1
        self._result, self._key, self._path = result, key, None
        self._store(obj, result, key)
        self._report(obj, result)
        self._set_kinds(obj, result)
        return result

    @staticmethod
    def _set_kinds(obj, result):
        kinds = [int(k) for k in result.topology.face_kind]
        if list(obj.FaceKinds) != kinds:
            obj.FaceKinds = kinds

    def _store(self, obj, result, key):
        with tempfile.TemporaryDirectory(prefix="kirigami-") as tmp:
            folder = os.path.join(tmp, "solved")
            os.mkdir(folder)
            write_solved(result, folder, preview=False, report=False)
            archive = os.path.join(tmp, "solved.zip")
            with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as z:
                for name in sorted(os.listdir(folder)):
                    z.write(os.path.join(folder, name), name)
            obj.SolvedData = archive        # FreeCAD copies the file into the document
        obj.SolveKey = key

    def _restore(self, obj):
        tmp = tempfile.mkdtemp(prefix="kirigami-")
        try:
            with zipfile.ZipFile(obj.SolvedData) as z:
                z.extractall(tmp)
            return read_solved(tmp)
        except (OSError, zipfile.BadZipFile, KirigamiError) as exc:
            FreeCAD.Console.PrintWarning(f"{obj.Label}: stored solve unreadable ({exc}); solving again\n")
            return None
        finally:
            shutil.rmtree(tmp, ignore_errors=True)

    def _report(self, obj, result):
        metrics = result.metrics.as_dict()
        extra = {"converged": bool(result.converged), "failed": ", ".join(result.failed),
                 "iterations": int(result.iterations), "seconds": float(result.seconds),
                 "n_faces": int(result.topology.n_faces), "n_vertices": int(result.topology.n_vertices)}
        for name, _, field, _ in METRIC_PROPERTIES:
            value = extra[field] if field in extra else metrics[field]
            setattr(obj, name, value)
        if result.converged:
            FreeCAD.Console.PrintMessage(f"{obj.Label}: {result.summary()}\n")
        else:
            FreeCAD.Console.PrintWarning(f"{obj.Label}: {result.summary()}\n")

    def fold_path(self, obj):
        result = self.result(obj)
        if self._path is None:
            self._path = FoldPath.from_result(result)
        return self._path

    # ---- FreeCAD hooks ---------------------------------------------------------------------
    def execute(self, obj):
        import kirigami_wb_shapes

        # a bad input raises (DesignError / InputError): FreeCAD marks the object invalid and
        # shows the one-line message in the report view; non-convergence is a warning there
        result = self.result(obj)
        t = float(obj.Fold)
        points = result.M if t == 1.0 else self.fold_path(obj).vertices(t)
        shape = kirigami_wb_shapes.quads_shape(points, result.faces)
        placement = obj.Placement
        obj.Shape = shape
        obj.Placement = placement

    def onDocumentRestored(self, obj):
        self.__init_state()
        self.ensure_properties(obj)

    def __init_state(self):
        self.Type = self.TYPE
        self._result = None
        self._key = None
        self._path = None
        self._remeshed = None
        self.solve_count = 0

    def dumps(self):
        return {"Type": self.TYPE, "version": 1}

    def loads(self, state):
        self.__init_state()
        return None

    __getstate__ = dumps
    __setstate__ = loads


class UnfoldingFeature:
    """Proxy of an Unfolding object: the M-bar of its ``Kirigami`` laid flat in z = 0."""

    TYPE = "KirigamiFab::Unfolding"

    def __init__(self, obj):
        obj.Proxy = self
        self.Type = self.TYPE
        self._built = None
        self.ensure_properties(obj)

    def ensure_properties(self, obj):
        _add(obj, "App::PropertyLink", "Kirigami", "Unfolding", "the Kirigami object this is the unfolding of")
        _add(obj, "App::PropertyArea", "SheetArea", "Unfolding", "area of the sheet (faces of M-bar)", mode=1)
        _add(obj, "App::PropertyLength", "SheetWidth", "Unfolding", "extent of the unfolding along x", mode=1)
        _add(obj, "App::PropertyLength", "SheetHeight", "Unfolding", "extent of the unfolding along y", mode=1)
        _add(obj, "App::PropertyInteger", "Holes", "Unfolding", "holes cut into the sheet", mode=1)

    def execute(self, obj):
        import kirigami_wb_shapes

        parent = obj.Kirigami
        if not is_kirigami(parent):
            raise ValueError(f"{obj.Label}: Kirigami must link a Kirigami object")
        built = (parent.Name, parent.SolveKey)
        if built == getattr(self, "_built", None) and not obj.Shape.isNull():
            return                  # the parent only folded: the flat sheet is unchanged
        result = parent.Proxy.result(parent)
        shape = kirigami_wb_shapes.quads_shape(result.Mbar3, result.faces)
        placement = obj.Placement
        obj.Shape = shape
        obj.Placement = placement
        box = shape.BoundBox
        obj.SheetArea = shape.Area
        obj.SheetWidth = box.XLength
        obj.SheetHeight = box.YLength
        obj.Holes = len(result.topology.holes)
        self._built = (parent.Name, parent.SolveKey)

    def onDocumentRestored(self, obj):
        self.Type = self.TYPE
        self._built = None
        self.ensure_properties(obj)

    def dumps(self):
        return {"Type": self.TYPE, "version": 1}

    def loads(self, state):
        self.Type = self.TYPE
        self._built = None
        return None

    __getstate__ = dumps
    __setstate__ = loads


def _input_fingerprint(base, subelements) -> str:
    """Text that changes when the geometry of a mesh or Part input changes (the remeshing's cache key)."""
    if hasattr(base, "Mesh") and base.isDerivedFrom("Mesh::Feature"):
        points, facets = base.Mesh.Topology
        return hashlib.sha1(repr(([tuple(p) for p in points], facets)).encode()).hexdigest()
    shape = base.Shape
    face = shape.getElement(subelements[0]) if subelements else shape
    box = face.BoundBox
    return repr((round(face.Area, 9), box.XMin, box.YMin, box.ZMin, box.XMax, box.YMax, box.ZMax,
                 [tuple(v.Point) for v in face.Vertexes]))


def _status_bar_progress(label: str):
    """A solver progress callback showing the stage, iteration and cost in the status bar."""
    import FreeCADGui
    from PySide import QtCore, QtGui

    bar = FreeCADGui.getMainWindow().statusBar()

    def progress(stage, iteration, cost):
        bar.showMessage(f"{label}: solving ({stage}), iteration {iteration}, cost {cost:.3g}")
        QtGui.QApplication.processEvents(QtCore.QEventLoop.ExcludeUserInputEvents)

    return progress


# ---- creation (used by the commands and by scripts) --------------------------------------------
def make_kirigami(doc=None, base=None, subelements=(), surface=None, name="Kirigami", **values):
    """Add a Kirigami object; ``values`` set properties (KirigamiType="CB", TopSize=0.4, ...).

    Does not recompute; call ``doc.recompute()``.
    """
    doc = doc or FreeCAD.ActiveDocument or FreeCAD.newDocument()
    obj = doc.addObject("Part::FeaturePython", name)
    KirigamiFeature(obj)
    if base is not None:
        obj.Base = (base, list(subelements))
    obj.Surface = surface if surface is not None else default_surface()
    for key, value in values.items():
        if key not in obj.PropertiesList:
            raise AttributeError(f"Kirigami has no property {key!r}")
        setattr(obj, key, value)
    if FreeCAD.GuiUp:
        import kirigami_wb_viewproviders

        kirigami_wb_viewproviders.ViewProviderKirigami(obj.ViewObject)
        if base is not None and getattr(base, "ViewObject", None) is not None:
            base.ViewObject.Visibility = False
    return obj


def unfolding_of(kirigami):
    """The Unfolding object linked to a Kirigami object, or None."""
    for o in kirigami.InList:
        if is_unfolding(o) and o.Kirigami == kirigami:
            return o
    return None


def make_unfolding(kirigami, name="Unfolding", beside=True):
    """Add the Unfolding of a Kirigami (or return the existing one); recomputes it.

    beside: place the flat sheet next to the folded model (+x, 10 % of its size apart).
    """
    existing = unfolding_of(kirigami)
    if existing is not None:
        return existing
    doc = kirigami.Document
    obj = doc.addObject("Part::FeaturePython", name)
    UnfoldingFeature(obj)
    obj.Kirigami = kirigami
    if FreeCAD.GuiUp:
        import kirigami_wb_viewproviders

        kirigami_wb_viewproviders.ViewProviderUnfolding(obj.ViewObject)
    if kirigami.isValid() and not kirigami.Shape.isNull():
        obj.recompute()
        folded, flat = kirigami.Shape.BoundBox, obj.Shape.BoundBox
        if beside and flat.isValid():
            gap = 0.1 * max(folded.DiagonalLength, flat.DiagonalLength)
            obj.Placement.Base = FreeCAD.Vector(folded.XMax + gap - flat.XMin, folded.Center.y - flat.Center.y,
                                                folded.ZMin - flat.ZMin)
            obj.recompute()
    return obj
