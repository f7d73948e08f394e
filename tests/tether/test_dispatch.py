"""numpy's dispatch, as tether sets it (tether/__init__.py): the names are this numpy's, and a
trajectory does not hang on the SIMD kernels the machine has."""

import json
import os
import subprocess
import sys

import pytest

import tether

pytestmark = pytest.mark.process


def python(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-W", "always", *args],
        env={**os.environ, **(env or {})},
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
    )


def test_tether_turns_numpy_s_avx512_kernels_off_by_names_this_numpy_knows():
    env = {k: v for k, v in os.environ.items() if k != "NPY_DISABLE_CPU_FEATURES"}
    shown = subprocess.run(
        [
            sys.executable,
            "-W",
            "always",
            "-c",
            "import os, tether, numpy; print(os.environ['NPY_DISABLE_CPU_FEATURES'])",
        ],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    assert shown.stdout.strip() == tether.NUMPY_DISPATCH_OFF
    assert "NPY_DISABLE_CPU_FEATURES" not in shown.stderr, shown.stderr  # numpy warns of a name it does not dispatch


def test_a_run_is_the_same_with_numpy_s_avx2_kernels_off(tmp_path):
    """With the AVX2 kernels off too (baseline SSE only), every tick of paper-rng is the same."""
    runs = {}
    for name, off in (("tether's", tether.NUMPY_DISPATCH_OFF), ("baseline", "X86_V3 " + tether.NUMPY_DISPATCH_OFF)):
        summary = tmp_path / f"{name}.json"
        python(
            "-m",
            "tether",
            "sim",
            "paper-rng",
            "--ticks",
            "1500",
            "--summary",
            str(summary),
            env={"NPY_DISABLE_CPU_FEATURES": off},
        )
        runs[name] = json.loads(summary.read_text())
    keep = ("link_breaks", "leader_path", "centroid_path", "links_final")
    assert {k: runs["baseline"][k] for k in keep} == {k: runs["tether's"][k] for k in keep}
