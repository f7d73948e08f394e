"""tether: connectivity-preserving robot swarms (Cezayirli & Kerestecioglu) over Eclipse Zenoh."""

import os
import sys

__version__ = "0.1.0"

NUMPY_DISPATCH_OFF = "X86_V4 AVX512_ICL AVX512_SPR"
"""numpy's AVX-512 kernels, turned off, so that a machine with AVX-512 takes the AVX2 ones: the
kernels' last bits (sin, cos, arctan2 among them) may differ, and a 4,633-tick run amplifies one
bit into another trajectory (paper-rng ended with 54 link breaks where the README was first
written and with 76 on an AVX2 machine that computes it with and without its AVX2 kernels alike,
tests/tether/test_dispatch.py). Set before numpy is first imported (every tether process imports
tether first; a program that imported numpy before tether keeps its dispatch), for this process
and the processes it starts."""

if "numpy" not in sys.modules:
    os.environ.setdefault("NPY_DISABLE_CPU_FEATURES", NUMPY_DISPATCH_OFF)
