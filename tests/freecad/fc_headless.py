"""Workbench tests inside real FreeCAD, headless: ``freecadcmd tests/freecad/fc_headless.py``.

Run by tests/freecad/test_freecad_workbench.py with FREECAD_USER_DATA pointing at a temporary
folder whose Mod/KirigamiFab links to the repository, so FreeCAD itself loads the workbench
(package.xml -> freecad_workbench/Init.py). freecadcmd exits 0 on an uncaught exception, so
this script ends with an explicit os._exit(status) and prints one summary line:
``KIRIGAMI-HEADLESS: ran N failures F errors E skipped S``.

Environment: KIRIGAMI_TEST_OUT (a writable folder for documents and exports).
"""
import os
import sys
import traceback
import unittest

OUT = os.environ.get("KIRIGAMI_TEST_OUT") or os.path.join(os.getcwd(), "kirigami-fc-test")
DESIGN = "enneper:n=4"           # 16 base faces: B has 80 faces, CB 48
N_BASE = 16


class ConsoleRecorder:
    """Record what goes to FreeCAD's report view (PrintWarning / PrintError)."""

    def __init__(self, console):
        self.console = console
        self.warnings, self.errors = [], []

    def __enter__(self):
        self.saved = self.console.PrintWarning, self.console.PrintError
        self.console.PrintWarning = lambda text: (self.warnings.append(text), self.saved[0](text))
        self.console.PrintError = lambda text: (self.errors.append(text), self.saved[1](text))
        return self

    def __exit__(self, *exc):
        self.console.PrintWarning, self.console.PrintError = self.saved
        return False


def main():
    import FreeCAD
    import numpy as np
    import Part

    os.makedirs(OUT, exist_ok=True)

    class Base(unittest.TestCase):
        maxDiff = None

        def setUp(self):
            self.doc = FreeCAD.newDocument(self._testMethodName)

        def tearDown(self):
            FreeCAD.closeDocument(self.doc.Name)

        def kirigami(self, **values):
            import kirigami_wb_feature

            values.setdefault("surface", DESIGN)
            obj = kirigami_wb_feature.make_kirigami(self.doc, **values)
            self.doc.recompute()
            self.assertTrue(obj.isValid(), f"{obj.Label} invalid: {obj.State}")
            return obj

    class TestLoading(unittest.TestCase):
        def test_workbench_was_loaded_by_freecad_from_the_mod_folder(self):
            import kirigami_wb_locator

            mod = os.path.join(os.environ["FREECAD_USER_DATA"], "Mod", "KirigamiFab")
            self.assertTrue(kirigami_wb_locator.WORKBENCH_DIR.startswith(mod), kirigami_wb_locator.WORKBENCH_DIR)

        def test_library_and_venv_come_first_on_sys_path(self):
            import kirigami_fab
            import kirigami_wb_locator

            paths, notes = kirigami_wb_locator.library_paths()
            self.assertEqual(notes, [])
            self.assertEqual(sys.path[:len(paths)], paths)
            self.assertTrue(os.path.realpath(kirigami_fab.__path__[0]).startswith(os.path.realpath(kirigami_wb_locator.REPO_DIR)))
            self.assertIn(".venv", np.__file__)    # the venv's numpy, not Debian's

        def test_package_xml_is_accepted_by_freecad_0_20(self):
            import kirigami_wb_locator

            md = FreeCAD.Metadata(os.path.join(kirigami_wb_locator.REPO_DIR, "package.xml"))
            self.assertEqual(md.Name, "KirigamiFab")
            (wb,) = md.Content["workbench"]
            self.assertEqual(wb.Classname, "KirigamiWorkbench")
            self.assertEqual(os.path.normpath(wb.Subdirectory), "freecad_workbench")
            version = tuple(int(x) for x in wb.FreeCADMin.split("."))
            self.assertLessEqual(version, (0, 20, 2))
            # 0.20's Addon Manager reads <depend> as other addons (numpy is none): deps come from .venv
            self.assertEqual(list(md.Depend) + list(wb.Depend), [])
            self.assertTrue(os.path.isfile(os.path.join(kirigami_wb_locator.REPO_DIR, md.Icon)))

        def test_library_imports_inside_freecad(self):
            import kirigami_wb_locator

            self.assertIsNone(kirigami_wb_locator.check_library())

        def test_every_icon_exists(self):
            import kirigami_wb_locator

            for name in ("KirigamiWorkbench", "Kirigami", "Unfolding", "Create", "Fold", "ExportSheets", "ExportStep",
                         "OpenReport"):
                self.assertTrue(os.path.isfile(kirigami_wb_locator.icon(name)), name)

    class TestKirigamiObject(Base):
        def test_surface_design_solves_and_shows_M(self):
            obj = self.kirigami()
            result = obj.Proxy.result(obj)
            self.assertEqual(obj.Proxy.solve_count, 1)
            self.assertEqual(obj.FaceCount, 5 * N_BASE)
            self.assertEqual(len(obj.Shape.Faces), obj.FaceCount)
            self.assertEqual(obj.Converged, result.converged)
            self.assertAlmostEqual(obj.LErr, result.metrics.l_err)
            self.assertAlmostEqual(obj.ClosureMax, result.metrics.closure_max)
            self.assertEqual(list(obj.FaceKinds), [int(k) for k in result.topology.face_kind])
            for prop in ("Converged", "LErr", "PlanarityMax", "FaceCount"):
                self.assertIn("ReadOnly", obj.getEditorMode(prop), prop)
            # face i of the shape is face i of M (planar faces within M's planarity error)
            mean_edge = float(np.mean(np.linalg.norm(result.M[result.faces] - result.M[np.roll(result.faces, -1, 1)], axis=2)))
            for i in (0, 7, len(result.faces) - 1):
                corners = np.array([tuple(v.Point) for v in obj.Shape.Faces[i].OuterWire.OrderedVertexes])
                want = result.M[result.faces[i]]
                dist = np.linalg.norm(corners[:, None] - want[None], axis=2).min(axis=1)
                self.assertLess(dist.max(), 1e-2 * mean_edge)
            box = obj.Shape.BoundBox
            np.testing.assert_allclose([box.XMin, box.YMin, box.ZMin], result.M.min(axis=0), atol=1e-2 * mean_edge)
            np.testing.assert_allclose([box.XMax, box.YMax, box.ZMax], result.M.max(axis=0), atol=1e-2 * mean_edge)
            self.assertTrue(all(f.isValid() for f in obj.Shape.Faces))

        def test_every_kind_of_the_library_is_offered_and_solves(self):
            from kirigami_fab.kinds import kind_names

            obj = self.kirigami()
            self.assertEqual(list(obj.getEnumerationsOfProperty("KirigamiType")), list(kind_names()))
            obj.KirigamiType = "support"                  # B with the box tops shared: seamless tops
            self.doc.recompute()
            result = obj.Proxy.result(obj)
            self.assertEqual(result.kind.lower(), "support")
            self.assertNotIn("sf", obj.Proxy.solve_options(obj))   # the kind's own top size (1)
            self.assertEqual(len(obj.Shape.Faces), result.topology.n_faces)

        def test_each_type_solves_with_its_own_defaults(self):
            """A C made in FreeCAD gets C's fairness weight (the workbench used to pass B's 1e-4)."""
            from kirigami_fab.kinds import get_kind

            obj = self.kirigami()
            obj.KirigamiType = "C"
            obj.Iterations = 1                            # the settings, not the convergence, are under test
            self.doc.recompute()
            self.assertNotIn("w_fair", obj.Proxy.solve_options(obj))
            result = obj.Proxy.result(obj)
            self.assertEqual(result.parameters["w_fair"], get_kind("C").defaults.w_fair)
            obj.FairnessWeight = 2e-3                     # a weight given is passed on
            self.doc.recompute()
            self.assertEqual(obj.Proxy.result(obj).parameters["w_fair"], 2e-3)

        def test_property_change_recomputes_and_resolves(self):
            obj = self.kirigami()
            faces_b = len(obj.Shape.Faces)
            obj.KirigamiType = "CB"
            self.assertIn("Touched", obj.State)
            self.doc.recompute()
            self.assertEqual(obj.Proxy.solve_count, 2)
            self.assertEqual(obj.FaceCount, 3 * N_BASE)
            self.assertEqual(len(obj.Shape.Faces), 3 * N_BASE)
            self.assertNotEqual(faces_b, len(obj.Shape.Faces))
            boxes = set(obj.Proxy.result(obj).topology.box_faces.tolist())
            obj.CheckerboardParity = 1                    # the boxes move to the other colour
            self.doc.recompute()
            self.assertEqual(obj.Proxy.solve_count, 3)
            self.assertEqual(obj.FaceCount, 3 * N_BASE)
            other = set(obj.Proxy.result(obj).topology.box_faces.tolist())
            self.assertEqual(len(other), len(boxes))
            self.assertFalse(other & boxes)
            before = obj.Shape.BoundBox
            obj.TopSize = 0.35
            self.doc.recompute()
            self.assertEqual(obj.Proxy.solve_count, 4)
            self.assertNotAlmostEqual(before.ZLength, obj.Shape.BoundBox.ZLength, places=3)

        def test_fold_moves_along_the_path_without_solving(self):
            obj = self.kirigami()
            result = obj.Proxy.result(obj)
            obj.Fold = 0.0
            self.doc.recompute()
            self.assertEqual(obj.Proxy.solve_count, 1)
            flat = obj.Shape.BoundBox
            self.assertLess(flat.ZLength, 1e-6)
            self.assertAlmostEqual(flat.XMin, float(result.Mbar[:, 0].min()), places=5)
            self.assertAlmostEqual(flat.YMax, float(result.Mbar[:, 1].max()), places=5)
            areas = []
            for t in (0.0, 0.5, 1.0):
                obj.Fold = t
                self.doc.recompute()
                areas.append(obj.Shape.Area)
            self.assertEqual(obj.Proxy.solve_count, 1)
            # faces move (nearly) rigidly: the area stays that of the sheet (up to M's L-Err and the
            # slight bending of the connected sheet between the end states)
            self.assertAlmostEqual(areas[0], areas[1], delta=1e-2 * areas[0])
            self.assertAlmostEqual(areas[0], areas[2], delta=1e-2 * areas[0])
            self.assertNotAlmostEqual(obj.Shape.BoundBox.ZLength, flat.ZLength, places=1)

        def test_unfolding_child_lies_flat_and_follows_its_kirigami(self):
            import kirigami_wb_feature

            obj = self.kirigami()
            unfolding = kirigami_wb_feature.make_unfolding(obj)
            self.doc.recompute()
            self.assertTrue(unfolding.isValid())
            self.assertIs(kirigami_wb_feature.unfolding_of(obj), unfolding)
            self.assertIs(kirigami_wb_feature.make_unfolding(obj), unfolding)     # one per kirigami
            result = obj.Proxy.result(obj)
            self.assertEqual(len(unfolding.Shape.Faces), len(result.faces))
            self.assertLess(unfolding.Shape.BoundBox.ZLength, 1e-9)
            p = result.Mbar[result.faces]
            shoelace = 0.5 * np.abs(np.sum(p[:, :, 0] * np.roll(p[:, :, 1], -1, 1) - np.roll(p[:, :, 0], -1, 1) * p[:, :, 1], axis=1)).sum()
            self.assertAlmostEqual(unfolding.SheetArea.Value, shoelace, delta=1e-6 * shoelace)
            self.assertEqual(unfolding.Holes, len(result.topology.holes))
            # beside the folded model, not on top of it
            self.assertGreater(unfolding.Shape.BoundBox.XMin, obj.Shape.BoundBox.XMax)
            obj.KirigamiType = "CB"
            self.doc.recompute()
            self.assertEqual(len(unfolding.Shape.Faces), 3 * N_BASE)

        def test_default_design_is_a_user_preference(self):
            import kirigami_wb_feature

            params = FreeCAD.ParamGet(kirigami_wb_feature.PARAMETERS)
            self.assertEqual(kirigami_wb_feature.make_kirigami(self.doc).Surface, "enneper:n=8")
            params.SetString("DefaultSurface", "torus:n=5")
            try:
                self.assertEqual(kirigami_wb_feature.make_kirigami(self.doc).Surface, "torus:n=5")
            finally:
                params.RemString("DefaultSurface")

        def test_non_convergence_is_reported_in_the_report_view(self):
            import kirigami_wb_feature

            with ConsoleRecorder(FreeCAD.Console) as rec:
                obj = kirigami_wb_feature.make_kirigami(self.doc, surface=DESIGN, Iterations=1)
                self.doc.recompute()
            self.assertTrue(obj.isValid())
            self.assertFalse(obj.Converged)
            self.assertNotEqual(obj.FailedChecks, "")
            self.assertTrue(any("NOT converged" in w and obj.Label in w for w in rec.warnings), rec.warnings)

        def test_bad_inputs_mark_the_object_invalid_with_a_message(self):
            import kirigami_wb_feature
            import Mesh

            with ConsoleRecorder(FreeCAD.Console):
                obj = kirigami_wb_feature.make_kirigami(self.doc, surface="nosuchsurface:n=4")
                self.doc.recompute()
            self.assertFalse(obj.isValid())
            fan = self.doc.addObject("Mesh::Feature", "Fan")      # three triangles: not split quads
            v = [FreeCAD.Vector(0, 0, 0), FreeCAD.Vector(10, 0, 0), FreeCAD.Vector(10, 10, 0), FreeCAD.Vector(0, 10, 2)]
            fan.Mesh = Mesh.Mesh([[v[0], v[1], v[2]], [v[0], v[2], v[3]], [v[0], v[3], FreeCAD.Vector(-5, 5, 0)]])
            with ConsoleRecorder(FreeCAD.Console):
                obj2 = kirigami_wb_feature.make_kirigami(self.doc, base=fan)
                self.doc.recompute()
            self.assertFalse(obj2.isValid())
            with self.assertRaises(AttributeError):
                kirigami_wb_feature.make_kirigami(self.doc, NoSuchProperty=1)

    class TestInputs(Base):
        def test_quad_mesh_imported_by_freecad(self):
            import Mesh
            from kirigami_fab.io.obj import write_obj
            from kirigami_fab.mesh.surfaces import parse_surface

            base = parse_surface(DESIGN).base_mesh()
            path = os.path.join(OUT, "design.obj")
            write_obj(path, base.vertices, base.faces)
            feature = self.doc.addObject("Mesh::Feature", "Design")
            feature.Mesh = Mesh.Mesh(path)                  # FreeCAD splits the quads
            obj = self.kirigami(base=feature)
            self.assertEqual(obj.FaceCount, 5 * N_BASE)
            result = obj.Proxy.result(obj)
            np.testing.assert_allclose(result.base.vertices, base.vertices, atol=1e-4)
            # editing the mesh re-solves
            path2 = os.path.join(OUT, "design-raised.obj")
            write_obj(path2, np.asarray(base.vertices) + [0, 0, 5], base.faces)
            feature.Mesh = Mesh.Mesh(path2)
            feature.touch()          # FreeCAD 0.20 does not mark a Mesh::Feature touched on assignment
            self.doc.recompute()
            self.assertEqual(obj.Proxy.solve_count, 2)
            self.assertAlmostEqual(obj.Proxy.result(obj).base.vertices[:, 2].min(), base.vertices[:, 2].min() + 5, places=4)

        def test_part_face_is_sampled_on_its_parameter_grid(self):
            import kirigami_wb_feature

            cylinder = self.doc.addObject("Part::Feature", "Cylinder")
            cylinder.Shape = Part.makeCylinder(60, 80, FreeCAD.Vector(), FreeCAD.Vector(0, 0, 1), 90)
            name = next(f"Face{i + 1}" for i, f in enumerate(cylinder.Shape.Faces)
                        if f.Surface.__class__.__name__ == "Cylinder")
            obj = kirigami_wb_feature.make_kirigami(self.doc, base=cylinder, subelements=[name], SamplesU=4, SamplesV=3)
            design, text = obj.Proxy.design(obj)
            self.assertEqual(design.n_faces, 12)
            r = np.hypot(design.vertices[:, 0], design.vertices[:, 1])
            np.testing.assert_allclose(r, 60, atol=1e-9)
            face = cylinder.Shape.getElement(name)
            self.assertGreater(float(np.dot(design.face_normals.mean(axis=0), tuple(face.normalAt(0.5, 0.5)))), 0)
            self.assertIn(name, text)
            self.doc.recompute()
            self.assertTrue(obj.isValid(), obj.State)
            self.assertEqual(obj.FaceCount, 5 * 12)

        def test_a_trimmed_face_is_sampled_with_a_warning(self):
            import kirigami_wb_feature

            cut = Part.makeCylinder(60, 80, FreeCAD.Vector(), FreeCAD.Vector(0, 0, 1), 90).cut(
                Part.makeBox(30, 30, 30, FreeCAD.Vector(40, 0, 0)))
            solid = self.doc.addObject("Part::Feature", "Cut")
            solid.Shape = cut
            name = next(f"Face{i + 1}" for i, f in enumerate(cut.Faces) if f.Surface.__class__.__name__ == "Cylinder")
            obj = kirigami_wb_feature.make_kirigami(self.doc, base=solid, subelements=[name], SamplesU=3, SamplesV=3)
            with ConsoleRecorder(FreeCAD.Console) as rec:
                design, _ = obj.Proxy.design(obj)
            self.assertEqual(design.n_faces, 9)
            self.assertTrue(any("trimmed" in w and name in w for w in rec.warnings), rec.warnings)

        def test_part_face_is_remeshed_along_its_principal_lines_when_the_type_needs_them(self):
            """The issue's wavy B-spline face (interpolated through an 11 x 11 grid): its parameter grid is a
            principal net only by accident. For CB (auto) the base mesh is the library's generator run on the
            face's tessellation, the same mesh ``kirigami-fab base --field principal --for CB`` makes; for B
            it stays the parameter grid."""
            import kirigami_wb_feature
            from kirigami_fab.kinds.kind_check import base_mesh_from_triangles
            from kirigami_fab.kinds.needs import principal_net_measure

            x = np.linspace(0, 200, 11)
            rows = [[FreeCAD.Vector(float(a), float(b), float(25 * np.sin(a / 200 * 2.2 * np.pi) *
                                                               np.cos(b / 200 * 1.4 * np.pi))) for a in x] for b in x]
            surface = Part.BSplineSurface()
            surface.interpolate(rows)
            feature = self.doc.addObject("Part::Feature", "Wavy")
            feature.Shape = surface.toShape()
            obj = kirigami_wb_feature.make_kirigami(self.doc, base=feature, subelements=["Face1"], KirigamiType="CB",
                                                    BaseFaces=120)
            design, text, cuts = obj.Proxy.design_and_cuts(obj)
            self.assertIn("remeshed", text)
            self.assertLess(abs(design.n_faces - 120), 20)
            face = feature.Shape.Faces[0]
            points, facets = face.tessellate(1e-3 * face.BoundBox.DiagonalLength)
            library, _ = base_mesh_from_triangles(np.array([tuple(p) for p in points]), np.array(facets), "CB", 120)
            np.testing.assert_array_equal(design.faces, library.mesh.faces)
            np.testing.assert_allclose(design.vertices, library.mesh.vertices, atol=1e-9)
            self.assertEqual([list(c) for c in cuts], [list(c) for c in library.cuts])
            diagonal = face.BoundBox.DiagonalLength
            for v in design.vertices[::7]:
                self.assertLess(face.distToShape(Part.Vertex(FreeCAD.Vector(*v)))[0], 1e-3 * diagonal)
            self.assertTrue(principal_net_measure(design)["principal"])
            obj.BaseMesh = "grid"                                  # the parameter grid, as before
            grid, text, cuts = obj.Proxy.design_and_cuts(obj)
            self.assertEqual((grid.n_faces, cuts), (obj.SamplesU * obj.SamplesV, ()))
            self.assertIn("sampled", text)
            obj.BaseMesh = "auto"
            obj.KirigamiType = "B"                                 # B needs no principal net: the grid
            self.assertIn("sampled", obj.Proxy.design(obj)[1])

        def test_triangle_mesh_is_remeshed_for_a_principal_type(self):
            """A mesh of plain triangles (not split quads) was refused; for C it gets a principal base mesh."""
            import kirigami_wb_feature
            import Mesh

            sphere = Part.makeSphere(80, FreeCAD.Vector(), FreeCAD.Vector(0, 0, 1), 30, 90)
            cap = next(f for f in sphere.Faces if f.Surface.__class__.__name__ == "Sphere")
            points, facets = cap.tessellate(0.2)
            feature = self.doc.addObject("Mesh::Feature", "Cap")
            feature.Mesh = Mesh.Mesh([[points[i] for i in tri] for tri in facets])
            obj = kirigami_wb_feature.make_kirigami(self.doc, base=feature, KirigamiType="C", BaseFaces=80)
            design, text, _ = obj.Proxy.design_and_cuts(obj)
            self.assertIn("remeshed", text)
            self.assertLess(abs(design.n_faces - 80), 16)
            r = np.linalg.norm(design.vertices, axis=1)
            np.testing.assert_allclose(r, 80, rtol=2e-3)
            obj.KirigamiType = "B"                                 # B takes the mesh as quads: it has none
            from kirigami_fab.errors import DesignError

            with self.assertRaises(DesignError):
                obj.Proxy.design(obj)

        def test_part_shell_of_quads_becomes_the_base_mesh(self):
            import kirigami_wb_feature
            from kirigami_fab.mesh.surfaces import parse_surface

            base = parse_surface(DESIGN).base_mesh()
            faces = []
            for k, quad in enumerate(base.faces):
                pts = [FreeCAD.Vector(*base.vertices[i]) for i in quad]
                if k % 2:                       # CAD wires run either way round
                    pts = pts[::-1]
                faces.append(Part.makeFilledFace(Part.makePolygon(pts + [pts[0]]).Edges))
            shell = self.doc.addObject("Part::Feature", "Shell")
            shell.Shape = Part.Compound(faces)
            obj = kirigami_wb_feature.make_kirigami(self.doc, base=shell)
            design, text = obj.Proxy.design(obj)
            self.assertEqual((design.n_faces, design.n_vertices), (base.n_faces, base.n_vertices))
            self.assertIn("shell", text)

    class TestDocuments(Base):
        def test_save_and_reopen_keeps_objects_and_solution(self):
            import kirigami_wb_feature

            obj = self.kirigami(KirigamiType="CB", TopSize=0.4)
            unfolding = kirigami_wb_feature.make_unfolding(obj)
            self.doc.recompute()
            M = np.array(obj.Proxy.result(obj).M)
            lerr, faces, area = obj.LErr, len(obj.Shape.Faces), unfolding.Shape.Area
            path = os.path.join(OUT, "saved.FCStd")
            self.doc.saveAs(path)
            FreeCAD.closeDocument(self.doc.Name)
            self.doc = FreeCAD.openDocument(path)
            obj, unfolding = self.doc.getObject("Kirigami"), self.doc.getObject("Unfolding")
            self.assertTrue(kirigami_wb_feature.is_kirigami(obj))
            self.assertTrue(kirigami_wb_feature.is_unfolding(unfolding))
            self.assertIs(unfolding.Kirigami, obj)
            self.assertEqual((obj.KirigamiType, obj.TopSize), ("CB", 0.4))
            self.assertAlmostEqual(obj.LErr / lerr, 1.0, places=9)     # FreeCAD keeps 12 digits
            self.assertEqual(len(obj.Shape.Faces), faces)
            self.assertAlmostEqual(unfolding.Shape.Area, area)
            self.assertIn("ReadOnly", obj.getEditorMode("LErr"))
            # the solution comes back from the document: folding needs no solve
            obj.Fold = 0.5
            self.doc.recompute()
            self.assertTrue(obj.isValid())
            self.assertEqual(obj.Proxy.solve_count, 0)
            np.testing.assert_allclose(obj.Proxy.result(obj).M, M, rtol=1e-8, atol=1e-6)   # OBJ keeps 10 digits
            obj.TopSize = 0.45                               # a real change solves again
            self.doc.recompute()
            self.assertEqual(obj.Proxy.solve_count, 1)

    class TestExport(Base):
        def test_export_sheets_writes_what_the_cli_writes(self):
            import subprocess

            import kirigami_wb_export
            import kirigami_wb_locator

            obj = self.kirigami(Material="plywood1.5")
            out = os.path.join(OUT, "sheets-wb")
            # force: this tests the export path; whether enneper:n=4 converges is the solver's business
            written = kirigami_wb_export.export_sheets(obj, out, ["dxf", "svg"], reproducible=True, force=True)
            names = sorted(os.path.basename(p) for p in written)
            self.assertIn("manifest.json", names)
            self.assertTrue(any(n.endswith(".dxf") for n in names) and any(n.endswith(".svg") for n in names))
            cli = os.path.join(OUT, "sheets-cli")
            exe = os.path.join(kirigami_wb_locator.REPO_DIR, ".venv", "bin", "kirigami-fab")
            run = subprocess.run([exe, "export", "--surface", DESIGN, "--material", "plywood1.5", "--out", cli,
                                  "--formats", "dxf,svg", "--reproducible", "--quiet", "--force"],
                                 capture_output=True, text=True, timeout=600)
            self.assertEqual(run.returncode, 0, run.stderr)
            self.assertEqual(sorted(os.listdir(cli)), names)
            for name in names:                  # the same solve, the same files, byte for byte
                if name.endswith((".svg", ".dxf", ".json")):
                    with open(os.path.join(out, name), "rb") as a, open(os.path.join(cli, name), "rb") as b:
                        self.assertEqual(a.read(), b.read(), name)

        def test_report_holds_the_objects_result_and_sheets(self):
            import json

            import kirigami_wb_export
            from kirigami_fab.io.report_html import decode_array, read_report_data

            obj = self.kirigami(Material="paper300gsm")
            result = obj.Proxy.result(obj)
            path = kirigami_wb_export.write_report(obj, os.path.join(OUT, "report-wb"))
            self.assertEqual(os.path.basename(path), "report.html")
            with open(path, encoding="utf-8") as f:
                data = read_report_data(f.read())
            self.assertEqual(data["report"]["metrics"], json.loads(json.dumps(result.metrics.as_dict())))
            self.assertEqual(data["report"]["converged"], bool(result.converged))
            np.testing.assert_array_equal(decode_array(data["mesh"]["folded"], "f8", 3), result.M)
            self.assertEqual(data["sheets"]["material"]["name"], "paper300gsm")
            self.assertTrue(data["sheets"]["bill"])
            self.assertEqual(obj.Proxy.solve_count, 1)      # the report reuses the object's solve

        def test_export_step_writes_one_solid_per_face(self):
            import kirigami_wb_export

            obj = self.kirigami(Material="cardboard1")
            out = os.path.join(OUT, "step")
            written = kirigami_wb_export.export_step(obj, out, force=True)
            names = {os.path.basename(p) for p in written}
            self.assertTrue({"folded.step", "flat.step"} <= names, names)
            for name in ("folded.step", "flat.step"):
                shape = Part.read(os.path.join(out, name))
                self.assertEqual(len(shape.Solids), obj.FaceCount, name)
                self.assertTrue(all(s.isValid() and s.Volume > 0 for s in shape.Solids))
            from kirigami_fab.fabrication import load_material

            thickness = load_material("cardboard1").thickness
            flat = Part.read(os.path.join(out, "flat.step"))
            self.assertAlmostEqual(flat.BoundBox.ZLength, thickness, delta=1e-3)   # one sheet thick
            result = obj.Proxy.result(obj)
            p = result.Mbar[result.faces]
            area = 0.5 * np.abs(np.sum(p[:, :, 0] * np.roll(p[:, :, 1], -1, 1) - np.roll(p[:, :, 0], -1, 1) * p[:, :, 1], axis=1)).sum()
            # the sheet as cut: its area times the thickness, less the fold gaps the material needs
            self.assertLessEqual(flat.Volume, area * thickness * (1 + 1e-6))
            self.assertGreater(flat.Volume, 0.9 * area * thickness)

        def test_export_to_an_unwritable_place_fails_cleanly(self):
            import kirigami_wb_export
            from kirigami_fab.errors import ExportError

            obj = self.kirigami()
            blocker = os.path.join(OUT, "a-file")
            with open(blocker, "w") as f:
                f.write("x")
            with self.assertRaises(ExportError):
                kirigami_wb_export.export_sheets(obj, os.path.join(blocker, "sub"), ["svg"], force=True)
            if not obj.Converged:             # and a kirigami that did not converge needs force
                with self.assertRaisesRegex(ExportError, "did not converge"):
                    kirigami_wb_export.export_sheets(obj, os.path.join(OUT, "never"), ["svg"])
                self.assertFalse(os.path.exists(os.path.join(OUT, "never")))

    loader = unittest.TestLoader()
    suite = unittest.TestSuite()
    for case in (TestLoading, TestKirigamiObject, TestInputs, TestDocuments, TestExport):
        suite.addTests(loader.loadTestsFromTestCase(case))
    only = os.environ.get("KIRIGAMI_TEST_ONLY")
    if only:
        suite = unittest.TestSuite(t for t in suite if only in t.id())
    result = unittest.TextTestRunner(stream=sys.stdout, verbosity=2).run(suite)
    print(f"KIRIGAMI-HEADLESS: ran {result.testsRun} failures {len(result.failures)} "
          f"errors {len(result.errors)} skipped {len(result.skipped)}", flush=True)
    return 0 if result.wasSuccessful() else 1


try:
    status = main()
except Exception:          # an error outside the tests must not exit 0 (freecadcmd would)
    traceback.print_exc()
    status = 3
sys.stdout.flush()
sys.stderr.flush()
os._exit(status)
