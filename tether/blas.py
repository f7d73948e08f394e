"""Imported first by the `tether` command, before numpy loads: every tether process is one of
several sharing the machine's cores, and OpenBLAS's own worker threads only compete with them (at
256 robots they doubled the monitor's CPU per tick). Export OPENBLAS_NUM_THREADS to choose
otherwise. The library alone (tether.sim, in a notebook) leaves the setting alone."""

import os

BLAS_THREADS = "1"
os.environ.setdefault("OPENBLAS_NUM_THREADS", BLAS_THREADS)
