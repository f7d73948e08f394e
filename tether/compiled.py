"""How tether compiles a kernel: numba's `njit`, cached on disk (`python -m tether.warm` fills the
cache), releasing the GIL, with numpy's error model (x / 0 is inf or nan, as in numpy, not an
exception). Every `@compiled` function is a loop over arrays, called through a typed wrapper."""

from numba import njit

compiled = njit(cache=True, nogil=True, error_model="numpy")
