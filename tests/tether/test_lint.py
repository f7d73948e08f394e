"""The import contracts of `make lint` hold the layering: a core module that imports a process
package breaks them."""

import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def copy_of_the_repo(into: Path) -> Path:
    files = subprocess.run(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    for name in files:
        if (ROOT / name).is_file():
            (into / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(ROOT / name, into / name)
    return into


def test_the_import_contracts_catch_a_core_module_importing_a_process(tmp_path):
    """`make test` runs `make lint` itself (once): here only the import contracts run, on a copy of
    the tree whose core imports a process, and must name that import."""
    repo = copy_of_the_repo(tmp_path / "repo")
    kernel = repo / "tether" / "law" / "rows.py"
    kernel.write_text(kernel.read_text() + "\n\nfrom tether.agents.controller import Controller  # noqa: E402, F401\n")
    broken = subprocess.run(
        [sys.executable, str(repo / "tools" / "lint_imports.py"), str(repo)],
        cwd=repo,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert broken.returncode != 0
    assert "tether.law.rows -> tether.agents.controller" in broken.stdout + broken.stderr
