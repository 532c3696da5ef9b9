"""Correspondence, initialisation and sparse Levenberg-Marquardt optimisation of M and M-bar."""
