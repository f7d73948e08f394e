"""The image's steps, without a Docker engine: a fresh venv follows docker/Dockerfile (its COPY
lines into a build folder, its RUN line from its WORKDIR, with the venv's pip and python first on
PATH), and then:

- the compiled kernels' cache is in the installed package (site-packages), none in the copied
  source tree (the Dockerfile warms the package it installed, not the tree it was built from);
- an agent of that install connects to a world and claims its robots within a few seconds of
  starting (an unwarmed one compiles for tens of seconds first: 41 s measured in issue 26).

The venv takes tether's dependencies from the project's own venv (a .pth file) and installs
tether itself with `pip install --no-deps`, as the image installs it (pip fetches setuptools for
the build from the package index). Slow: the RUN line compiles every kernel once."""

import datetime
import os
import re
import shlex
import shutil
import subprocess
import sys
import sysconfig
import time
from pathlib import Path

import pytest

from tether import bus
from tether.launch import free_port

pytestmark = [pytest.mark.process, pytest.mark.slow]

ROOT = Path(__file__).resolve().parents[2]
DOCKERFILE = ROOT / "docker" / "Dockerfile"
CONNECT_WITHIN = 5.0
"""Seconds from an agent's start to its claims; on a loaded machine, or 1.5 times (and 3 s) what
an agent of the warmed source tree takes beside it (an unwarmed one compiles for tens of seconds)."""


def steps() -> list[tuple[str, str]]:
    """(instruction, argument) for each line of the Dockerfile, continuations joined."""
    text = re.sub(r"\\\n", " ", DOCKERFILE.read_text())
    out = []
    for line in text.splitlines():
        line = line.strip()
        if line and not line.startswith("#"):
            word, _, rest = line.partition(" ")
            out.append((word.upper(), rest.strip()))
    return out


def copy(workdir: Path, arg: str) -> None:
    """A COPY line: files into a folder (`./`, `dir/`), a folder to its target."""
    *sources, target = shlex.split(arg)
    dest = workdir / target
    for source in sources:
        path = ROOT / source
        if path.is_dir():
            shutil.copytree(path, dest, ignore=shutil.ignore_patterns("__pycache__"), dirs_exist_ok=True)
        elif target.endswith("/"):
            dest.mkdir(parents=True, exist_ok=True)
            shutil.copy(path, dest / path.name)
        else:
            shutil.copy(path, dest)


def logged_at(text: str, pattern: str) -> float:
    """The wall-clock time (epoch seconds) of the first log line matching `pattern`."""
    m = re.search(r"^(\d{4}-\d\d-\d\d \d\d:\d\d:\d\d),(\d{3}) " + pattern, text, re.M)
    assert m, text[-3000:]
    return datetime.datetime.strptime(m.group(1), "%Y-%m-%d %H:%M:%S").timestamp() + int(m.group(2)) / 1000


def test_the_image_warms_its_installed_package_and_an_agent_connects_at_once(tmp_path):
    venv, python = tmp_path / "venv", tmp_path / "venv" / "bin" / "python"
    subprocess.run([sys.executable, "-m", "venv", venv], check=True)
    purelib = "import sysconfig; print(sysconfig.get_paths()['purelib'])"
    site = Path(subprocess.check_output([python, "-c", purelib], text=True).strip())
    (site / "tether-deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")  # the dependencies only
    env = {**os.environ, "PATH": f"{venv / 'bin'}:{os.environ['PATH']}", "PIP_NO_DEPS": "1"}
    env.pop("VIRTUAL_ENV", None)
    root = tmp_path / "image"  # the image's / (a RUN line's `cd /` stays on the real one, outside the tree too)
    workdir, built, ran = root, None, []
    for word, arg in steps():
        if word == "WORKDIR":
            workdir = root / arg.lstrip("/")
            workdir.mkdir(parents=True, exist_ok=True)
        elif word == "COPY":
            copy(workdir, arg)
            built = workdir
        elif word == "RUN":
            done = subprocess.run(["sh", "-c", arg], cwd=workdir, env=env, capture_output=True, text=True, timeout=900)
            assert done.returncode == 0, done.stderr[-3000:]
            ran.append(arg)
    assert ran and built is not None, steps()
    installed = site / "tether"
    assert (installed / "__init__.py").is_file()
    assert list(installed.rglob("*.nbi")), "the RUN line left no compiled kernel in the installed package"
    assert not list(built.rglob("*.nbi")), "the RUN line compiled the copied source tree"

    world_at, log = f"tcp/127.0.0.1:{free_port()}", tmp_path / "world.log"
    command = [sys.executable, "-m", "tether", "world", "paper", "--ticks", "5", "--run", "image", "--listen", world_at]
    with open(log, "w") as err:
        world = subprocess.Popen(command, cwd=ROOT, stdin=subprocess.DEVNULL, stderr=err)
    try:
        with bus.open_session(bus.config(connect=[world_at])) as session:  # until the world serves the run
            until = time.monotonic() + 120
            while not bus.infos(session, "image") and time.monotonic() < until:
                assert world.poll() is None, log.read_text()[-3000:]
        agent = ["agent", "--run", "image", "--connect", world_at, "--robots"]
        began = time.time()
        image = subprocess.Popen(["tether", *agent, "16-31"], cwd=workdir, env=env, stderr=subprocess.PIPE, text=True)
        source = subprocess.Popen(
            [sys.executable, "-m", "tether", *agent, "0-15"], cwd=ROOT, stderr=subprocess.PIPE, text=True
        )
        errs = [p.communicate(timeout=180)[1] for p in (image, source)]
        assert [image.returncode, source.returncode] == [0, 0], errs
        assert world.wait(timeout=60) == 0, log.read_text()[-3000:]
    finally:
        if world.poll() is None:
            world.kill()
        world.wait()
    took = [logged_at(err, r"tether\.agent INFO agent \S+ steers 16 robots") - began for err in errs]
    print(
        f"claimed its robots {took[0]:.1f} s after it started (the image's agent), {took[1]:.1f} s (the source tree's)"
    )
    assert took[0] < max(CONNECT_WITHIN, 1.5 * took[1] + 3), errs[0][-3000:]
