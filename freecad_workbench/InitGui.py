# KirigamiFab workbench, GUI part. FreeCAD executes this file with separate globals and locals,
# so the class imports what it needs inside its methods.


class KirigamiWorkbench(Workbench):  # noqa: F821 (Workbench is provided by FreeCAD)
    """Design, solve, fold and export box kirigami (kirigami_fab)."""

    import kirigami_wb_locator

    MenuText = "KirigamiFab"
    ToolTip = "Freeform box kirigami: solve a design, show its unfolding, fold it, export laser sheets and STEP"
    Icon = kirigami_wb_locator.icon("KirigamiWorkbench")
    del kirigami_wb_locator

    def Initialize(self):
        import FreeCAD
        import kirigami_wb_locator

        problem = kirigami_wb_locator.check_library()
        if problem:
            FreeCAD.Console.PrintError(problem + "\n")
        import kirigami_wb_commands

        self.appendToolbar("Kirigami", list(kirigami_wb_commands.COMMANDS))
        self.appendMenu("&Kirigami", list(kirigami_wb_commands.COMMANDS))

    def Activated(self):
        pass

    def Deactivated(self):
        pass

    def ContextMenu(self, recipient):
        import kirigami_wb_commands

        if recipient == "Tree":
            self.appendContextMenu("Kirigami", list(kirigami_wb_commands.COMMANDS))

    def GetClassName(self):
        return "Gui::PythonWorkbench"


Gui.addWorkbench(KirigamiWorkbench())  # noqa: F821 (Gui is provided by FreeCAD)
