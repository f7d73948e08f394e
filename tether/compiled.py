"""How tether compiles a kernel: numba's `njit`, cached on disk (`python -m tether.warm` fills the
cache), releasing the GIL, with numpy's error model (x / 0 is inf or nan, as in numpy, not an
exception). Every `@compiled` function is a loop over arrays, called through a typed wrapper.

numba keys a cached kernel on its own file only, so a kernel in one file that calls a kernel in
another would keep the callee's old code, inlined, after the callee's file changed. tether's
kernels are therefore cached in a directory named by a digest of every kernel file (`KERNELS`):
any edit to any of them starts a fresh cache."""

from __future__ import annotations

import hashlib
import importlib.util
import os
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any, TypeVar, cast

from numba import config, njit
from numba.np import linalg

PACKAGE = Path(__file__).resolve().parent

KERNELS = (
    "compiled.py",
    "fused.py",
    "geometry.py",
    "rng.py",
    "law/bounds.py",
    "law/corner.py",
    "law/decide.py",
    "law/rngbound.py",
    "law/rows.py",
    "law/safe.py",
    "law/steps.py",
    "model/sensing.py",
    "wire/scan.py",
)
"""The files, under the package, that hold `@compiled` kernels (tests/tether/test_compiled.py
checks the list against the sources)."""

PREFIX = "tether-"


def digest(paths: Iterable[Path]) -> str:
    """The first 16 hex digits of the SHA-1 of the files' names and contents, in the given order."""
    h = hashlib.sha1()
    for path in paths:
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def cache_base() -> Path:
    """Where the kernel caches live: under `NUMBA_CACHE_DIR` if it is set, else in the package's
    `__pycache__` (numba's own choice) when it is writable, else in the user's cache directory."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    tree = PACKAGE / "__pycache__"
    if os.access(tree if tree.exists() else PACKAGE, os.W_OK):
        return tree / "numba"
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "tether" / "numba"


CACHE = cache_base() / (PREFIX + digest(PACKAGE / name for name in KERNELS))
"""This version's kernel cache."""

_njit = njit(cache=True, nogil=True, error_model="numpy")


def _ensure_blas() -> None:
    """numba's BLAS check without its import of `scipy.linalg`: that scipy is installed, with the
    Fortran integer width numba was built for."""
    if importlib.util.find_spec("scipy") is None:
        raise ImportError("scipy 0.16+ is required for linear algebra")
    linalg._check_lapack_int_width()


if hasattr(linalg, "_check_lapack_int_width"):
    # numba's CPU target checks for a BLAS the first time it loads (numba.np.arraymath's import)
    # by importing scipy.linalg, about 0.3 s of CPU in every process's start-up, though only the 3D
    # corner's kernels call LAPACK; they import scipy's when they first run, as before
    linalg.ensure_blas = _ensure_blas

F = TypeVar("F", bound=Callable[..., Any])


def compiled(fn: F) -> F:
    """`fn` compiled, its cache in `CACHE` (numba reads its cache directory when it decorates)."""
    settings: Any = config  # numba's config module sets its attributes at run time
    saved = settings.CACHE_DIR
    settings.CACHE_DIR = str(CACHE)
    try:
        return cast(F, _njit(fn))
    finally:
        settings.CACHE_DIR = saved


def stale() -> list[Path]:
    """The caches of other versions of the kernels, beside this one's."""
    base = CACHE.parent
    if not base.is_dir():
        return []
    return sorted(p for p in base.iterdir() if p.is_dir() and p.name.startswith(PREFIX) and p != CACHE)
