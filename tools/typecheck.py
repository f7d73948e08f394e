"""mypy over every package, under the names they are installed as (`make lint` runs it).

mypy names a file by its folder: `agents/node.py` would be `agents.node`, while the code imports it
as `tether.agents.node` (setuptools' `package-dir` installs `agents/`, `world/` and `monitor/` under
`tether`, through an import hook mypy cannot follow). This runs mypy with the configuration in
pyproject.toml (`[tool.mypy]`) and renames each of those folders' files to its installed module, so
one package's imports of another are checked, not read as missing. Arguments go on to mypy.
"""

from __future__ import annotations

import sys
import time
import tomllib
from pathlib import Path

from mypy import util
from mypy.fscache import FileSystemCache
from mypy.main import process_options, run_build
from mypy.modulefinder import BuildSource

ROOT = Path(__file__).resolve().parent.parent


def renames(pyproject: Path) -> dict[str, str]:
    """A folder's top-level name -> the package it is installed as, from `[tool.setuptools.package-dir]`."""
    dirs: dict[str, str] = tomllib.loads(pyproject.read_text())["tool"]["setuptools"]["package-dir"]
    return {folder: package for package, folder in dirs.items() if folder != package.replace(".", "/")}


def installed(source: BuildSource, names: dict[str, str]) -> BuildSource:
    """The source under its installed module name (unchanged when its folder is not renamed)."""
    top, dot, rest = source.module.partition(".")
    if top not in names:
        return source
    return BuildSource(source.path, names[top] + dot + rest, source.text, source.base_dir, source.followed)


def main(args: list[str]) -> int:
    """Check, print mypy's messages and summary; mypy's exit code (0 clean, 1 errors, 2 blocked)."""
    t0 = time.time()
    fscache = FileSystemCache()
    sources, options = process_options(args, fscache=fscache)
    names = renames(ROOT / "pyproject.toml")
    sources = [installed(source, names) for source in sources]
    _, messages, blockers = run_build(sources, options, fscache, t0, sys.stdout, sys.stderr)
    formatter = util.FancyFormatter(sys.stdout, sys.stderr, options.hide_error_codes)
    n_errors, _, n_files = util.count_stats(messages)
    if n_errors:
        print(formatter.format_error(n_errors, n_files, len(sources), blockers=blockers))
        return 2 if blockers else 1
    print(formatter.format_success(len(sources), options.color_output))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
