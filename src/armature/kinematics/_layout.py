"""Layout constants of the packed chain (see ``_kernels``), importable without numba."""

REC = 20  # floats per joint record
HEAD = 2  # floats before the first record: n, dof
