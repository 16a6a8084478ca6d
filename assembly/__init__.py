"""Assembly of the Dirichlet-energy matrix Q from patch geometry (numba kernels + validating API)."""
