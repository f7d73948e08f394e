"""Imported first by the `tether` command, before numpy loads: every tether process is one of
several sharing the machine's cores, and OpenBLAS's own worker threads only compete with them
(micro.json's `openblas`: a dense eigendecomposition's CPU on one thread and on two). Export
OPENBLAS_NUM_THREADS to choose otherwise. The library alone (tether.sim, in a notebook) leaves the setting alone."""

import os

BLAS_THREADS = "1"
os.environ.setdefault("OPENBLAS_NUM_THREADS", BLAS_THREADS)
