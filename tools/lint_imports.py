"""Check the import contracts of pyproject.toml ([tool.importlinter]) with import-linter.

The folders agents/, world/ and monitor/ are installed as tether.agents, tether.world and
tether.monitor (setuptools' package-dir), which import-linter cannot see in the source tree: this
lays the sources out as installed, in a temporary folder, and lints that.

    python tools/lint_imports.py [ROOT]"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
import tomllib
from pathlib import Path


def layout(root: Path, into: Path) -> None:
    """Copy the Python sources of `root` into `into` as pyproject's package-dir installs them."""
    mapping = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]["package-dir"]
    for package, folder in sorted(mapping.items()):
        target = into.joinpath(*package.split("."))
        for source in (root / folder).rglob("*.py"):
            relative = source.relative_to(root / folder)
            if any(part.startswith(".") or part == "__pycache__" for part in relative.parts):
                continue
            destination = target / relative
            destination.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(source, destination)


def main(root: Path) -> int:
    from importlinter.cli import lint_imports

    with tempfile.TemporaryDirectory() as tmp:
        layout(root, Path(tmp))
        shutil.copyfile(root / "pyproject.toml", Path(tmp) / "pyproject.toml")
        here = os.getcwd()
        os.chdir(tmp)
        sys.path[:0] = [tmp]
        for name in [m for m in sys.modules if m == "tether" or m.startswith("tether.")]:
            del sys.modules[name]
        try:
            return lint_imports(config_filename="pyproject.toml", no_cache=True, no_logo=True)
        finally:
            os.chdir(here)


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1] if len(sys.argv) > 1 else Path(__file__).resolve().parents[1]).resolve()))
