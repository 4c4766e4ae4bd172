"""Shared plumbing below everything else: validators, atomic I/O, Dask, the Numba cache."""
