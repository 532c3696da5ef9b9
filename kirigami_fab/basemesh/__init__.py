"""From a triangle surface (a scan, a CAD export) to a quad base mesh along a cross field.

The pipeline of :func:`remesh.generate_base_mesh`: direction fields (fields.py), cuts to a disk
(cut.py), parametrisations (param.py, seamless.py), quad extraction (extract.py), the net
optimisation (optimize_net.py) and the quality of a net (quality.py). Sample triangle surfaces
to run it on: :mod:`kirigami_fab.mesh.samples`.
"""
