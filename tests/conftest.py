"""Before any test module imports numpy: tether's own setting of numpy's dispatch (tether/__init__.py),
so the in-process runs the tests compare with are the processes' bit for bit on every machine."""

import pytest  # (pytest does not import numpy)

import tether  # noqa: F401

SHARED = ("paper_run", "secure_lab", "ws_protocol")
"""Session fixtures that several files read: under pytest-xdist (`make test` runs two workers),
every test that uses one goes to the same worker, so each is built once."""


def pytest_collection_modifyitems(items):
    """Each test's xdist group (`--dist loadgroup`): the first shared session fixture it uses, else
    its file, so a module's fixtures are built once too."""
    for item in items:
        used = [name for name in SHARED if name in getattr(item, "fixturenames", ())]
        item.add_marker(pytest.mark.xdist_group(used[0] if used else item.location[0]))
