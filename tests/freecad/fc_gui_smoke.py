"""GUI smoke test of the workbench in real FreeCAD under Xvfb:

    QTWEBENGINE_DISABLE_SANDBOX=1 xvfb-run -a -s "-screen 0 1280x1024x24" freecad tests/freecad/fc_gui_smoke.py

Activates the workbench, runs every command (opening and closing its task panel), drives the
panels like a user, and saves a screenshot of the 3D view. The GUI would stay open, so the
script ends with os._exit(status) and prints ``KIRIGAMI-GUI: ran N failures F errors E`` and
``KIRIGAMI-SCREENSHOT: <path>``.

Environment: KIRIGAMI_TEST_OUT (writable folder), KIRIGAMI_SCREENSHOT (PNG path; default
OUT/kirigami-3dview.png).
"""
import os
import sys
import time
import traceback
import unittest

OUT = os.environ.get("KIRIGAMI_TEST_OUT") or os.path.join(os.getcwd(), "kirigami-fc-gui")
SCREENSHOT = os.environ.get("KIRIGAMI_SCREENSHOT") or os.path.join(OUT, "kirigami-3dview.png")
FOLD_SHOT = os.path.join(os.path.dirname(os.path.abspath(SCREENSHOT)), "kirigami-fold50.png")
PANEL_SHOT = os.path.join(os.path.dirname(os.path.abspath(SCREENSHOT)), "kirigami-taskpanel.png")
DESIGN = "enneper:n=4"
N_BASE = 16


def main():
    import FreeCAD
    import FreeCADGui as Gui
    import numpy as np
    from PySide import QtGui

    os.makedirs(OUT, exist_ok=True)
    os.makedirs(os.path.dirname(os.path.abspath(SCREENSHOT)), exist_ok=True)

    def process_events(seconds=0.05):
        end = time.time() + seconds
        while time.time() < end:
            QtGui.QApplication.processEvents()
            time.sleep(0.005)

    class TestWorkbenchGui(unittest.TestCase):
        doc = None

        @classmethod
        def setUpClass(cls):
            Gui.activateWorkbench("KirigamiWorkbench")
            import kirigami_wb_feature

            # new kirigami start from this small design (a user preference; the default is n=8)
            FreeCAD.ParamGet(kirigami_wb_feature.PARAMETERS).SetString("DefaultSurface", DESIGN)
            cls.doc = FreeCAD.newDocument("KirigamiGui")

        def setUp(self):
            Gui.Selection.clearSelection()
            Gui.Control.closeDialog()
            process_events()

        def kirigami(self):
            import kirigami_wb_feature

            objs = [o for o in self.doc.Objects if kirigami_wb_feature.is_kirigami(o) and not o.Base]
            if not objs:
                Gui.runCommand("KirigamiFab_Create")
                panel = self._panel()
                panel.surface.setText(DESIGN)
                panel.accept()
                process_events()
                objs = [o for o in self.doc.Objects if kirigami_wb_feature.is_kirigami(o) and not o.Base]
            return objs[0]

        def assert_kind_colors(self, shown, kirigami):
            """Faces of ``shown`` are coloured by the kind (top / side / flat) of ``kirigami``'s faces."""
            import kirigami_wb_shapes

            want = kirigami_wb_shapes.face_colors(kirigami.FaceKinds)
            got = [tuple(c[:3]) for c in shown.ViewObject.DiffuseColor]
            self.assertEqual(len(got), len(want))
            np.testing.assert_allclose(got, want, atol=0.01)

        def _panel(self):
            """The task panel object FreeCAD shows (kept by the command module)."""
            import kirigami_wb_taskpanels

            panel = kirigami_wb_taskpanels.current_panel()
            self.assertIsNotNone(panel)
            return panel

        def test_00_workbench_activates_with_its_commands(self):
            self.assertIn("KirigamiWorkbench", Gui.listWorkbenches())
            self.assertEqual(Gui.activeWorkbench().name(), "KirigamiWorkbench")
            import kirigami_wb_commands

            for name in kirigami_wb_commands.COMMANDS:
                self.assertIn(name, Gui.listCommands())
            mw = Gui.getMainWindow()
            toolbar = mw.findChild(QtGui.QToolBar, "Kirigami")
            self.assertIsNotNone(toolbar)
            self.assertGreaterEqual(len([a for a in toolbar.actions() if a.text()]), 5)

        def test_01_create_opens_the_panel_and_cancel_removes_the_object(self):
            before = len(self.doc.Objects)
            Gui.runCommand("KirigamiFab_Create")
            process_events()
            self.assertTrue(Gui.Control.activeDialog())
            panel = self._panel()
            panel.surface.setText(DESIGN)
            panel.reject()
            process_events()
            self.assertFalse(Gui.Control.activeDialog())
            self.assertEqual(len(self.doc.Objects), before)

        def test_02_create_solves_and_shows_metrics(self):
            Gui.runCommand("KirigamiFab_Create")
            process_events()
            panel = self._panel()
            self.assertEqual(panel.surface.text(), DESIGN)          # the DefaultSurface preference
            panel.kind.setCurrentText("CB")
            self.assertTrue(panel.parity.isEnabled())
            panel.kind.setCurrentText("B")
            self.assertFalse(panel.parity.isEnabled())
            panel.apply()
            obj = panel.obj
            self.assertTrue(obj.isValid())
            text = panel.metrics.text()
            self.assertEqual("NOT converged" in text, not obj.Converged)      # the verdict is shown
            if not obj.Converged:
                self.assertIn(obj.FailedChecks.split(",")[0], text)
            self.assertIn(f"<td align='right'>{5 * N_BASE}</td>", text)
            process_events(0.2)
            self.assertTrue(Gui.getMainWindow().grab().save(PANEL_SHOT))    # the panel, for people
            self.assertTrue(panel.accept())
            process_events()
            self.assertFalse(Gui.Control.activeDialog())
            obj = self.kirigami()
            self.assertTrue(obj.isValid())
            self.assertEqual(obj.FaceCount, 5 * N_BASE)
            self.assertEqual(obj.ViewObject.Proxy.__class__.__name__, "ViewProviderKirigami")
            self.assert_kind_colors(obj, obj)

        def test_03_edit_panel_on_double_click_and_cancel_restores(self):
            obj = self.kirigami()
            Gui.ActiveDocument.setEdit(obj.Name, 0)
            process_events()
            self.assertTrue(Gui.Control.activeDialog())
            panel = self._panel()
            shape = obj.Shape.copy()
            panel.top_size.setValue(0.3)
            panel.apply()                                   # solved with s_f = 0.3 ...
            self.assertAlmostEqual(obj.TopSize, 0.3)
            self.assertFalse(obj.Shape.isEqual(shape))
            panel.reject()                                  # ... and cancelled
            process_events()
            self.assertFalse(Gui.Control.activeDialog())
            self.assertAlmostEqual(obj.TopSize, 0.5)
            self.assertTrue(obj.isValid())
            self.assertAlmostEqual(obj.Shape.Area, shape.Area, delta=1e-6 * shape.Area)
            Gui.ActiveDocument.setEdit(obj.Name, 0)          # OK keeps the change, one undo step
            process_events()
            panel = self._panel()
            panel.top_size.setValue(0.4)
            self.assertTrue(panel.accept())
            self.assertAlmostEqual(obj.TopSize, 0.4)
            self.assertIn("Edit kirigami", self.doc.UndoNames)
            self.doc.undo()
            self.doc.recompute()
            self.assertAlmostEqual(obj.TopSize, 0.5)

        def test_04_show_unfolding(self):
            import kirigami_wb_feature

            obj = self.kirigami()
            Gui.Selection.addSelection(obj)
            Gui.runCommand("KirigamiFab_ShowUnfolding")
            process_events()
            unfolding = kirigami_wb_feature.unfolding_of(obj)
            self.assertIsNotNone(unfolding)
            self.assertTrue(unfolding.isValid())
            self.assertTrue(unfolding.ViewObject.Visibility)
            self.assertIn(unfolding, obj.ViewObject.Proxy.claimChildren())
            self.assert_kind_colors(unfolding, obj)

        def test_05_fold_slider_and_animation(self):
            obj = self.kirigami()
            Gui.Selection.addSelection(obj)
            Gui.runCommand("KirigamiFab_Fold")
            process_events()
            self.assertTrue(Gui.Control.activeDialog())
            panel = self._panel()
            panel.slider.setValue(50)
            Gui.Selection.clearSelection()                    # no selection highlight in the picture
            view = Gui.ActiveDocument.ActiveView
            view.viewIsometric()
            view.fitAll()
            process_events(0.2)
            view.saveImage(FOLD_SHOT, 1000, 750, "White")     # half-way along the folding path
            panel.slider.setValue(25)
            self.assertAlmostEqual(obj.Fold, 0.25)
            self.assertLess(obj.Shape.BoundBox.ZLength, float(np.ptp(obj.Proxy.result(obj).M[:, 2])) + 1e-6)
            panel.play(True)
            deadline = time.time() + 30
            frames = set()
            while panel.playing and time.time() < deadline:
                process_events(0.02)
                frames.add(round(obj.Fold, 2))
            self.assertFalse(panel.playing)
            self.assertAlmostEqual(obj.Fold, 1.0)
            self.assertGreater(len(frames), 5)          # it went through the path, not in one jump
            panel.slider.setValue(60)
            self.assertTrue(panel.accept())
            process_events()
            self.assertFalse(Gui.Control.activeDialog())
            self.assertAlmostEqual(obj.Fold, 0.6)
            obj.Fold = 1.0
            self.doc.recompute()
            import kirigami_wb_feature

            self.assert_kind_colors(kirigami_wb_feature.unfolding_of(obj), obj)
            self.assert_kind_colors(obj, obj)

        def _export_panel(self, command, subfolder, material):
            """The export task panel of ``command`` on a fresh kirigami, writing to ``subfolder``."""
            obj = self.kirigami()
            Gui.Selection.addSelection(obj)
            Gui.runCommand(command)
            process_events()
            panel = self._panel()
            folder = os.path.join(OUT, subfolder)
            panel.folder.setText(folder)
            panel.material.setCurrentText(material)
            panel.force.setChecked(True)        # whether enneper:n=4 converges is the solver's business
            return panel, folder

        def test_06_export_sheets_panel(self):
            panel, folder = self._export_panel("KirigamiFab_ExportSheets", "gui-sheets", "paper300gsm")
            from kirigami_fab.io.registry import DEFAULT_FORMATS, WRITERS

            self.assertEqual(list(panel.formats), list(WRITERS))        # every sheet writer of the library
            self.assertEqual([n for n, box in panel.formats.items() if box.isChecked()], list(DEFAULT_FORMATS))
            for name, box in panel.formats.items():
                box.setChecked(name in ("svg", "dxf"))
            self.assertTrue(panel.accept())
            process_events()
            self.assertFalse(Gui.Control.activeDialog())
            names = os.listdir(folder)
            self.assertIn("manifest.json", names)
            self.assertTrue(any(n.endswith(".svg") for n in names))
            import json

            with open(os.path.join(folder, "manifest.json")) as f:
                self.assertIn("paper300gsm", json.dumps(json.load(f)))

        def test_07_export_step_panel(self):
            panel, folder = self._export_panel("KirigamiFab_ExportStep", "gui-step", "cardboard1")
            self.assertTrue(panel.accept())
            process_events()
            self.assertFalse(Gui.Control.activeDialog())
            self.assertTrue({"folded.step", "flat.step"} <= set(os.listdir(folder)))

        def test_07b_open_report_writes_the_page_and_opens_it(self):
            import kirigami_wb_commands

            obj = self.kirigami()
            obj.Material = "paper300gsm"
            Gui.Selection.addSelection(obj)
            opened = []
            real = kirigami_wb_commands.open_in_browser
            kirigami_wb_commands.open_in_browser = lambda path: opened.append(path) or True   # no browser in CI
            try:
                Gui.runCommand("KirigamiFab_OpenReport")
                process_events()
            finally:
                kirigami_wb_commands.open_in_browser = real
            self.assertEqual(len(opened), 1)
            self.assertTrue(opened[0].endswith("report.html") and os.path.isfile(opened[0]), opened)
            with open(opened[0], encoding="utf-8") as f:
                page = f.read()
            self.assertIn('id="report-data"', page)
            self.assertIn("paper300gsm", page)

        def test_08_create_from_a_selected_mesh(self):
            import Mesh
            from kirigami_fab.io.obj import write_obj
            from kirigami_fab.mesh.surfaces import parse_surface

            base = parse_surface("enneper:n=3").base_mesh()
            path = os.path.join(OUT, "gui-design.obj")
            write_obj(path, base.vertices, base.faces)
            feature = self.doc.addObject("Mesh::Feature", "Design")
            feature.Mesh = Mesh.Mesh(path)
            self.doc.recompute()
            Gui.Selection.addSelection(feature)
            Gui.runCommand("KirigamiFab_Create")
            process_events()
            panel = self._panel()
            self.assertIsNone(panel.surface)                # the design is the selection
            self.assertTrue(panel.accept())
            obj = [o for o in self.doc.Objects if getattr(o, "Base", None) and o.Base[0] == feature][0]
            self.assertTrue(obj.isValid())
            self.assertEqual(obj.FaceCount, 5 * 9)
            self.assertFalse(feature.ViewObject.Visibility)   # the design is hidden under the kirigami
            obj.ViewObject.Visibility = False                 # keep the screenshot to the first one

        def test_08b_create_from_a_selected_face(self):
            import Part

            cylinder = self.doc.addObject("Part::Feature", "Quarter")
            cylinder.Shape = Part.makeCylinder(60, 80, FreeCAD.Vector(0, 0, -150), FreeCAD.Vector(0, 0, 1), 90)
            self.doc.recompute()
            name = next(f"Face{i + 1}" for i, f in enumerate(cylinder.Shape.Faces)
                        if f.Surface.__class__.__name__ == "Cylinder")
            Gui.Selection.addSelection(self.doc.Name, cylinder.Name, name)
            Gui.runCommand("KirigamiFab_Create")
            process_events()
            panel = self._panel()
            self.assertIsNone(panel.surface)
            panel.samples_u.setValue(4)
            panel.samples_v.setValue(3)
            self.assertTrue(panel.accept())
            obj = [o for o in self.doc.Objects if getattr(o, "Base", None) and o.Base[0] == cylinder][0]
            self.assertEqual(tuple(obj.Base[1]), (name,))
            self.assertTrue(obj.isValid())
            self.assertEqual(obj.FaceCount, 5 * 12)
            obj.ViewObject.Visibility = False                 # keep the screenshot to the first one

        def test_09_screenshot_of_the_3d_view(self):
            obj = self.kirigami()
            view = Gui.ActiveDocument.ActiveView
            view.viewIsometric()
            view.fitAll()
            process_events(0.3)
            view.saveImage(SCREENSHOT, 1000, 750, "White")
            image = QtGui.QImage(SCREENSHOT)
            self.assertFalse(image.isNull())
            self.assertEqual((image.width(), image.height()), (1000, 750))
            # the kirigami is in the picture: enough pixels in the top (blue) and side (orange) colours
            blue = orange = 0
            for y in range(0, image.height(), 5):
                for x in range(0, image.width(), 5):
                    c = QtGui.QColor(image.pixel(x, y))
                    r, g, b = c.red(), c.green(), c.blue()
                    blue += b > r + 40 and b > g
                    orange += r > b + 60 and g > b + 20
            self.assertGreater(blue, 200)
            self.assertGreater(orange, 200)
            self.assertTrue(obj.ViewObject.Visibility)

        def test_10_saved_document_reopens_with_its_view_providers(self):
            import kirigami_wb_feature

            obj = self.kirigami()
            import shutil

            path = os.path.join(OUT, "gui-saved.FCStd")
            self.doc.saveAs(path)
            copy = os.path.join(OUT, "gui-reopened.FCStd")
            shutil.copyfile(path, copy)
            doc = FreeCAD.openDocument(copy)           # opened like a user would
            try:
                process_events(0.2)
                kirigamis = [o for o in doc.Objects if kirigami_wb_feature.is_kirigami(o)]
                self.assertTrue(kirigamis)
                for o in kirigamis:
                    self.assertEqual(o.ViewObject.Proxy.__class__.__name__, "ViewProviderKirigami")
                unfolding = [o for o in doc.Objects if kirigami_wb_feature.is_unfolding(o)]
                self.assertEqual(unfolding[0].ViewObject.Proxy.__class__.__name__, "ViewProviderUnfolding")
                k = doc.getObject(obj.Name)
                self.assertEqual(len(k.ViewObject.DiffuseColor), k.FaceCount)
                Gui.Selection.clearSelection()
                Gui.Selection.addSelection(k)
                Gui.runCommand("KirigamiFab_Fold")          # works on the re-opened object
                process_events()
                panel = self._panel()
                panel.slider.setValue(40)
                self.assertAlmostEqual(k.Fold, 0.4)
                self.assertEqual(k.Proxy.solve_count, 0)      # the solution came from the file
                panel.reject()
                self.assertAlmostEqual(k.Fold, 1.0)
            finally:
                Gui.Control.closeDialog()
                FreeCAD.closeDocument(doc.Name)
                FreeCAD.setActiveDocument(self.doc.Name)
                Gui.setActiveDocument(self.doc.Name)

    suite = unittest.TestLoader().loadTestsFromTestCase(TestWorkbenchGui)
    result = unittest.TextTestRunner(stream=sys.stdout, verbosity=2).run(suite)
    print(f"KIRIGAMI-GUI: ran {result.testsRun} failures {len(result.failures)} errors {len(result.errors)}", flush=True)
    if os.path.isfile(SCREENSHOT):
        print(f"KIRIGAMI-SCREENSHOT: {os.path.abspath(SCREENSHOT)}", flush=True)
    return 0 if result.wasSuccessful() else 1


def run():
    try:
        status = main()
    except Exception:          # an error outside the tests must not leave the GUI open or exit 0
        traceback.print_exc()
        status = 3
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(status)


# FreeCAD runs this file before its event loop starts: run once the main window is up.
from PySide import QtCore  # noqa: E402

QtCore.QTimer.singleShot(0, run)
