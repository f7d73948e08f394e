"""`make lint` holds the layering: a core module that imports a process package breaks it."""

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


def test_make_lint_passes_and_catches_a_core_module_importing_a_process(tmp_path):
    repo = copy_of_the_repo(tmp_path / "repo")

    venv = sys.executable.rsplit("/bin/", 1)[0]

    def lint():  # with this venv, taken as installed (-o: never reinstall it from the copy)
        return subprocess.run(
            ["make", "-s", "lint", f"VENV={venv}", "-o", f"{venv}/.installed"],
            cwd=repo,
            capture_output=True,
            text=True,
            timeout=300,
        )

    clean = lint()
    assert clean.returncode == 0, clean.stdout[-2000:] + clean.stderr[-2000:]
    kernel = repo / "tether" / "law" / "rows.py"
    kernel.write_text(kernel.read_text() + "\n\nfrom tether.agents.controller import Controller  # noqa: E402, F401\n")
    broken = lint()
    assert broken.returncode != 0
    assert "tether.law.rows -> tether.agents.controller" in broken.stdout + broken.stderr
