"""The kernels' cache is named by every kernel file's contents, so no cached kernel outlives an
edit of a kernel it calls from another file (tether.compiled)."""

from pathlib import Path

from tether import compiled, geometry
from tether.law import rows
from tether.model import sensing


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
