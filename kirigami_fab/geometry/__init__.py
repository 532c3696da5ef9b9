"""Geometry the kirigami reproduce (paper 3.3, 3.4).

Reference surfaces with closest points, discrete Gauss-Bonnet, Gauss curvature from the
unfolding, hole shapes, Combescure transforms, the spherical 4-bar of a CB node.
"""
