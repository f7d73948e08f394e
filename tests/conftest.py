"""Before any test module imports numpy: tether's own setting of numpy's dispatch (tether/__init__.py),
so the in-process runs the tests compare with are the processes' bit for bit on every machine."""

import tether  # noqa: F401
