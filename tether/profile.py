"""Per-stage timing and peak memory of a process, reported in its final message."""

from __future__ import annotations

import resource
import time
from collections import defaultdict
from contextlib import contextmanager


def peak_rss_mb() -> float:
    """Peak resident set size of this process (Linux reports ru_maxrss in KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


class Stages:
    """Accumulated seconds per named stage."""

    def __init__(self):
        self.seconds: dict[str, float] = defaultdict(float)

    @contextmanager
    def stage(self, name: str):
        started = time.perf_counter()
        try:
            yield
        finally:
            self.seconds[name] += time.perf_counter() - started

    def report(self) -> dict:
        return {**{f"{k}_seconds": round(v, 6) for k, v in self.seconds.items()}, "peak_rss_mb": round(peak_rss_mb(), 1)}
