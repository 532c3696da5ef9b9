"""Task panels (GUI only): edit a Kirigami, fold it, export sheets, export STEP.

Each panel is a plain object with ``form`` (a QWidget), ``accept`` and ``reject``, shown with
``FreeCADGui.Control.showDialog(panel)``. Widgets are attributes so scripts and the GUI smoke
test can drive them.
"""
from __future__ import annotations

import os

import FreeCAD
import FreeCADGui
from kirigami_fab.kinds import get_kind
from PySide import QtCore, QtGui

import kirigami_wb_feature
import kirigami_wb_locator


_shown = None


def show(panel):
    """Show a task panel (closing any open one); :func:`current_panel` returns it."""
    global _shown
    FreeCADGui.Control.closeDialog()
    FreeCADGui.Control.showDialog(panel)
    _shown = panel
    return panel


def current_panel():
    """The panel shown by :func:`show` while it is open, else None."""
    return _shown if _shown is not None and FreeCADGui.Control.activeDialog() else None


def _close():
    global _shown
    _shown = None
    FreeCADGui.Control.closeDialog()


def metrics_html(obj) -> str:
    """The verdict and metrics of a Kirigami object as a small HTML table."""
    if not obj.FaceCount:
        return "<i>not solved yet</i>"
    if obj.Converged:
        verdict = "<b style='color:#2a7d2a'>converged</b>"
    else:
        verdict = f"<b style='color:#b02020'>NOT converged</b>: {obj.FailedChecks}"
    rows = [(name, tip, getattr(obj, name)) for name, _, _, tip in kirigami_wb_feature.METRIC_PROPERTIES
            if name not in ("Converged", "FailedChecks")]
    cells = "".join(f"<tr><td title='{tip}'>{name}</td><td align='right'>"
                    f"{f'{value:.3g}' if isinstance(value, float) else value}</td></tr>" for name, tip, value in rows)
    return f"{verdict}<table cellspacing='2'>{cells}</table>"


class KirigamiTaskPanel:
    """Parameters and metrics of a Kirigami object. ``created``: cancel deletes the object."""

    def __init__(self, obj, created: bool = False):
        self.obj = obj
        self.created = created
        self.doc = obj.Document
        self.saved = {name: getattr(obj, name) for name in
                      ("Surface", "KirigamiType", "CheckerboardParity", "TopSize", "FairnessWeight", "Iterations",
                       "Material", "SamplesU", "SamplesV")}
        if not created:                 # the edit is one undo step (Create opens its own)
            self.doc.openTransaction("Edit kirigami")
        self.form = QtGui.QWidget()
        self.form.setWindowTitle("Kirigami")
        self.form.setWindowIcon(QtGui.QIcon(kirigami_wb_locator.icon("Kirigami")))
        layout = QtGui.QFormLayout(self.form)
        if obj.Base:
            subs = ", ".join(obj.Base[1])
            source = QtGui.QLabel(f"{obj.Base[0].Label}{' (' + subs + ')' if subs else ''}")
            layout.addRow("Design", source)
            self.surface = None
        else:
            self.surface = QtGui.QLineEdit(obj.Surface)
            self.surface.setToolTip("NAME[:key=value,...]: enneper, revolution, torus, ellipsoid, heightfield; "
                                    "n = faces per direction, size = mm")
            layout.addRow("Surface", self.surface)
        self.samples_u = QtGui.QSpinBox()
        self.samples_u.setRange(1, 500)
        self.samples_u.setValue(obj.SamplesU)
        self.samples_v = QtGui.QSpinBox()
        self.samples_v.setRange(1, 500)
        self.samples_v.setValue(obj.SamplesV)
        if obj.Base and not obj.Base[0].isDerivedFrom("Mesh::Feature"):
            row = QtGui.QHBoxLayout()
            row.addWidget(self.samples_u)
            row.addWidget(self.samples_v)
            layout.addRow("Samples u, v", row)
        self.kind = QtGui.QComboBox()
        self.kind.addItems(obj.getEnumerationsOfProperty("KirigamiType"))
        self.kind.setCurrentText(obj.KirigamiType)
        layout.addRow("Type", self.kind)
        self.parity = QtGui.QSpinBox()
        self.parity.setRange(0, 1)
        self.parity.setValue(obj.CheckerboardParity)
        self.parity.setToolTip("which colour of the checkerboard carries the boxes")
        self.parity.setEnabled(get_kind(obj.KirigamiType).checkerboard)
        self.kind.currentTextChanged.connect(lambda text: self.parity.setEnabled(get_kind(text).checkerboard))
        layout.addRow("CB boxes on colour", self.parity)
        self.top_size = QtGui.QDoubleSpinBox()
        self.top_size.setRange(0.05, 0.95)
        self.top_size.setSingleStep(0.05)
        self.top_size.setDecimals(3)
        self.top_size.setValue(obj.TopSize)
        layout.addRow("Top size s_f", self.top_size)
        self.fairness = QtGui.QLineEdit(repr(float(obj.FairnessWeight)))
        self.fairness.setToolTip("0: the type's default")
        self.fairness.setValidator(QtGui.QDoubleValidator(0.0, 1e6, 12))
        layout.addRow("Fairness w_fair", self.fairness)
        self.iterations = QtGui.QSpinBox()
        self.iterations.setRange(0, 100000)
        self.iterations.setSpecialValueText("default")
        self.iterations.setValue(obj.Iterations)
        layout.addRow("Iterations", self.iterations)
        self.material = QtGui.QComboBox()
        self.material.addItems(obj.getEnumerationsOfProperty("Material"))
        self.material.setCurrentText(obj.Material)
        layout.addRow("Material", self.material)
        self.solve_button = QtGui.QPushButton("Solve")
        self.solve_button.clicked.connect(self.apply)
        layout.addRow(self.solve_button)
        self.metrics = QtGui.QLabel(metrics_html(obj))
        self.metrics.setTextFormat(QtCore.Qt.RichText)
        self.metrics.setWordWrap(True)
        layout.addRow(self.metrics)

    def getStandardButtons(self):
        return int(QtGui.QDialogButtonBox.Ok | QtGui.QDialogButtonBox.Cancel)

    def _write(self):
        obj = self.obj
        if self.surface is not None:
            obj.Surface = self.surface.text()
        obj.SamplesU = self.samples_u.value()
        obj.SamplesV = self.samples_v.value()
        obj.KirigamiType = self.kind.currentText()
        obj.CheckerboardParity = self.parity.value()
        obj.TopSize = self.top_size.value()
        try:
            obj.FairnessWeight = float(self.fairness.text().replace(",", "."))
        except ValueError:
            FreeCAD.Console.PrintError(f"w_fair {self.fairness.text()!r} is not a number; kept {obj.FairnessWeight}\n")
        obj.Iterations = self.iterations.value()
        obj.Material = self.material.currentText()

    def apply(self):
        """Write the fields to the object, solve (recompute) and show the metrics."""
        self._write()
        QtGui.QApplication.setOverrideCursor(QtCore.Qt.WaitCursor)
        try:
            self.doc.recompute()
        finally:
            QtGui.QApplication.restoreOverrideCursor()
        if self.obj.isValid():
            self.metrics.setText(metrics_html(self.obj))
        else:
            self.metrics.setText("<b style='color:#b02020'>failed</b>: see the report view")

    def accept(self):
        self.apply()
        self.doc.commitTransaction()
        FreeCADGui.ActiveDocument.resetEdit()
        _close()
        return True

    def reject(self):
        self.doc.abortTransaction()     # Create: removes the object; edit: restores the properties
        if not self.created:
            for name, value in self.saved.items():
                if getattr(self.obj, name) != value:
                    setattr(self.obj, name, value)
            if "Touched" in self.obj.State or not self.obj.isValid():
                self.doc.recompute()
        FreeCADGui.ActiveDocument.resetEdit()
        _close()
        return True


class FoldTaskPanel:
    """A slider from flat (0) to folded (1) on a Kirigami's ``Fold``, and a folding animation."""

    STEPS = 100

    def __init__(self, obj, seconds: float = 2.0):
        self.obj = obj
        self.original = float(obj.Fold)
        self.form = QtGui.QWidget()
        self.form.setWindowTitle("Fold kirigami")
        self.form.setWindowIcon(QtGui.QIcon(kirigami_wb_locator.icon("Fold")))
        layout = QtGui.QVBoxLayout(self.form)
        row = QtGui.QHBoxLayout()
        row.addWidget(QtGui.QLabel("flat"))
        self.slider = QtGui.QSlider(QtCore.Qt.Horizontal)
        self.slider.setRange(0, self.STEPS)
        self.slider.setValue(round(self.original * self.STEPS))
        row.addWidget(self.slider)
        row.addWidget(QtGui.QLabel("folded"))
        layout.addLayout(row)
        self.value = QtGui.QLabel()
        layout.addWidget(self.value)
        buttons = QtGui.QHBoxLayout()
        self.play_button = QtGui.QPushButton("Play")
        self.play_button.setCheckable(True)
        buttons.addWidget(self.play_button)
        layout.addLayout(buttons)
        self.timer = QtCore.QTimer(self.form)
        self.timer.setInterval(max(1, int(1000 * seconds / 40)))
        self.frame_step = max(1, self.STEPS // 40)
        self.timer.timeout.connect(self._frame)
        self.play_button.toggled.connect(self.play)
        self.slider.valueChanged.connect(self.set_fold)
        self._show_value()

    def getStandardButtons(self):
        return int(QtGui.QDialogButtonBox.Ok | QtGui.QDialogButtonBox.Cancel)

    def _show_value(self):
        self.value.setText(f"Fold = {self.obj.Fold:.2f}")

    def set_fold(self, step: int):
        self.obj.Fold = step / self.STEPS
        self.obj.Document.recompute()
        self._show_value()
        FreeCADGui.updateGui()

    def play(self, on: bool = True):
        """Animate from flat to folded (starting from flat when already folded)."""
        if on:
            if self.slider.value() >= self.STEPS:
                self.slider.setValue(0)
            self.timer.start()
        else:
            self.timer.stop()
        if self.play_button.isChecked() != on:
            self.play_button.setChecked(on)

    @property
    def playing(self) -> bool:
        return self.timer.isActive()

    def _frame(self):
        step = min(self.STEPS, self.slider.value() + self.frame_step)
        self.slider.setValue(step)
        if step >= self.STEPS:
            self.play(False)

    def accept(self):
        self.timer.stop()
        _close()
        return True

    def reject(self):
        self.timer.stop()
        if float(self.obj.Fold) != self.original:
            self.obj.Fold = self.original
            self.obj.Document.recompute()
        _close()
        return True


class _ExportPanel:
    TITLE = ""
    ICON = ""

    def __init__(self, obj, folder: str | None = None):
        self.obj = obj
        self.written: list[str] = []
        self.form = QtGui.QWidget()
        self.form.setWindowTitle(self.TITLE)
        self.form.setWindowIcon(QtGui.QIcon(kirigami_wb_locator.icon(self.ICON)))
        self.layout = QtGui.QFormLayout(self.form)
        self.material = QtGui.QComboBox()
        self.material.addItems(obj.getEnumerationsOfProperty("Material"))
        self.material.setCurrentText(obj.Material)
        self.material_file = QtGui.QLineEdit()
        self.material_file.setPlaceholderText("or a material file PATH.toml")
        browse_material = QtGui.QPushButton("...")
        browse_material.clicked.connect(self._browse_material)
        row = QtGui.QHBoxLayout()
        row.addWidget(self.material_file)
        row.addWidget(browse_material)
        self.layout.addRow("Material", self.material)
        self.layout.addRow("", row)
        default = folder or os.path.join(os.path.dirname(obj.Document.FileName) if obj.Document.FileName
                                         else os.path.expanduser("~"), f"{obj.Label}-export")
        self.folder = QtGui.QLineEdit(default)
        browse = QtGui.QPushButton("...")
        browse.clicked.connect(self._browse_folder)
        row = QtGui.QHBoxLayout()
        row.addWidget(self.folder)
        row.addWidget(browse)
        self.layout.addRow("Folder", row)
        self.force = QtGui.QCheckBox("Export even if the kirigami did not converge")
        self.force.setChecked(False)
        self.reproducible = QtGui.QCheckBox("Reproducible (no dates: byte-identical files)")
        self.status = QtGui.QLabel()
        self.status.setWordWrap(True)

    def _finish_layout(self):
        self.layout.addRow(self.force)
        self.layout.addRow(self.reproducible)
        self.layout.addRow(self.status)

    def _browse_folder(self):
        path = QtGui.QFileDialog.getExistingDirectory(self.form, "Output folder", self.folder.text())
        if path:
            self.folder.setText(path)

    def _browse_material(self):
        path, _ = QtGui.QFileDialog.getOpenFileName(self.form, "Material", "", "Material (*.toml)")
        if path:
            self.material_file.setText(path)

    def material_choice(self) -> str:
        return self.material_file.text().strip() or self.material.currentText()

    def getStandardButtons(self):
        return int(QtGui.QDialogButtonBox.Ok | QtGui.QDialogButtonBox.Cancel)

    def export(self) -> list[str]:
        raise NotImplementedError

    def accept(self):
        from kirigami_fab.boundary import error_boundary
        from kirigami_fab.errors import KirigamiError

        QtGui.QApplication.setOverrideCursor(QtCore.Qt.WaitCursor)
        try:
            with error_boundary(self.obj.Label):  # any failure: one line, the panel stays open
                self.written = self.export()
        except KirigamiError as exc:
            QtGui.QApplication.restoreOverrideCursor()
            FreeCAD.Console.PrintError(f"{self.obj.Label}: {exc}\n")
            self.status.setText(f"<b style='color:#b02020'>failed</b>: {exc}")
            return False            # keep the panel open to fix the input
        QtGui.QApplication.restoreOverrideCursor()
        FreeCAD.Console.PrintMessage(f"{self.obj.Label}: wrote {len(self.written)} files to {self.folder.text()}\n")
        _close()
        return True

    def reject(self):
        _close()
        return True


class ExportSheetsTaskPanel(_ExportPanel):
    """Material, formats and folder; writes what ``kirigami-fab export`` writes."""

    TITLE = "Export sheets"
    ICON = "ExportSheets"

    def __init__(self, obj, folder: str | None = None):
        from kirigami_fab.io.registry import DEFAULT_FORMATS, WRITERS

        super().__init__(obj, folder)
        row = QtGui.QHBoxLayout()
        self.formats = {}
        for name in WRITERS:                       # the library's sheet writers
            box = QtGui.QCheckBox(name)
            box.setChecked(name in DEFAULT_FORMATS)
            self.formats[name] = box
            row.addWidget(box)
        self.layout.addRow("Formats", row)
        self._finish_layout()

    def export(self) -> list[str]:
        import kirigami_wb_export

        formats = [name for name, box in self.formats.items() if box.isChecked()]
        return kirigami_wb_export.export_sheets(self.obj, self.folder.text(), formats, self.material_choice(),
                                                reproducible=self.reproducible.isChecked(),
                                                force=self.force.isChecked())


class ExportStepTaskPanel(_ExportPanel):
    """Thick plates of the material as STEP solids: folded.step and flat.step."""

    TITLE = "Export STEP"
    ICON = "ExportStep"

    def __init__(self, obj, folder: str | None = None):
        super().__init__(obj, folder)
        self.fused = QtGui.QCheckBox("Also one fused solid (fused.step)")
        self.layout.addRow(self.fused)
        self._finish_layout()

    def export(self) -> list[str]:
        import kirigami_wb_export

        return kirigami_wb_export.export_step(self.obj, self.folder.text(), self.material_choice(),
                                              fused=self.fused.isChecked(), reproducible=self.reproducible.isChecked(),
                                              force=self.force.isChecked())
