# KirigamiFab workbench, application part (runs headless too: freecadcmd never runs InitGui.py).
# Make the kirigami_fab library (repository root and its .venv) importable inside FreeCAD.
# FreeCAD executes this file with separate globals and locals: keep the imports in the function.


def _kirigami_setup():
    import FreeCAD
    import kirigami_wb_locator

    for note in kirigami_wb_locator.setup_library_path():
        FreeCAD.Console.PrintWarning(f"KirigamiFab: {note}\n")


_kirigami_setup()
