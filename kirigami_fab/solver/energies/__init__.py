"""One module per energy; each builds its residuals and sparse Jacobian for all rows at once."""
