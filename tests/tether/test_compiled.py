"""The kernels' cache is named by every kernel file's contents, so no cached kernel outlives an
edit of a kernel it calls from another file (tether.compiled)."""

import subprocess
import sys
from pathlib import Path

import pytest

from tether import compiled, geometry, law
from tether.law import rows
from tether.model import sensing
from tether.params import Params
from tether.warm import Role, warm


def test_the_kernel_list_is_every_file_that_compiles():
    sources = {
        str(path.relative_to(compiled.PACKAGE))
        for path in compiled.PACKAGE.rglob("*.py")
        if "@compiled\n" in path.read_text()
    }
    assert sources | {"compiled.py"} == set(compiled.KERNELS)


def test_the_digest_follows_each_file_s_contents(tmp_path: Path):
    a, b = tmp_path / "a.py", tmp_path / "b.py"
    a.write_text("x = 1\n")
    b.write_text("y = 2\n")
    first = compiled.digest([a, b])
    assert compiled.digest([a, b]) == first  # the same contents, the same digest
    b.write_text("y = 3\n")  # an edit of the callee's file alone
    assert compiled.digest([a, b]) != first
    b.write_text("y = 2\n")
    assert compiled.digest([a, b]) == first


def test_the_cache_is_named_by_this_version_s_kernels():
    assert compiled.CACHE.name == compiled.PREFIX + compiled.digest(compiled.PACKAGE / n for n in compiled.KERNELS)
    for kernel in (geometry._all_pairs, rows.norm, sensing._to_body):
        assert Path(kernel.stats.cache_path).is_relative_to(compiled.CACHE)


def test_stale_lists_the_other_versions_only(tmp_path: Path, monkeypatch):
    monkeypatch.setattr(compiled, "CACHE", tmp_path / (compiled.PREFIX + "0" * 16))
    for name in (compiled.CACHE.name, compiled.PREFIX + "1" * 16, "someone-else"):
        (tmp_path / name).mkdir()
    assert compiled.stale() == [tmp_path / (compiled.PREFIX + "1" * 16)]


READINGS = """
import numpy as np
from tether.readings import Readings
rng = np.random.default_rng(1)  # six neighbours within 80° of one axis: the corner test's program runs
angles = np.stack([rng.uniform(0.2, 1.4, 6), rng.uniform(0.0, 6.2, 6)], 1)
readings = Readings.one(np.linspace(2.0, 9.0, 6), angles, dim=3)
"""
PROBE = f"""
import sys
from tether.warm import Role, warm
warm(Role.AGENT, (2,))
print("scipy.linalg" in sys.modules)
{READINGS}
from tether import law
from tether.params import Params
print(law.steer(Params(bound="corner"), readings, corners=True).steps.tolist())
print("scipy.linalg" in sys.modules)
"""


def test_a_2d_process_loads_its_kernels_without_scipy_linalg_and_3d_still_calls_lapack():
    out = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, check=True, timeout=120)
    before, steps, after = out.stdout.splitlines()
    assert before == "False"  # numba's BLAS check did not import it (tether.compiled)
    assert after == "True"  # the 3D corner's LAPACK call imported it when it first ran
    scope: dict = {}
    exec(READINGS, scope)  # the same readings here, where scipy.linalg is loaded: the same steps
    assert steps == str(law.steer(Params(bound="corner"), scope["readings"], corners=True).steps.tolist())


def test_warm_names_a_dimension_it_has_no_kernels_for():
    with pytest.raises(ValueError, match="no kernels for dimension 4"):
        warm(Role.AGENT, (4,))
