"""Deploying the controller: the C library's config (config.py, header.py), golden vectors
from the numba kernels (vectors.py), the ctypes binding (binding.py) and the simulator with
the C controller in its loop (sil.py). The C sources are in the repository's c/ folder."""
