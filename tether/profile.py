"""Per-stage timing and peak memory of a process, reported in its final message."""

from __future__ import annotations

import resource
import time
from collections import defaultdict


def peak_rss_mb() -> float:
    """Peak resident set size of this process (Linux reports ru_maxrss in KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


class Stages:
    """Accumulated seconds per named stage, and the CPU time of the whole process (every thread,
    zenoh's included) since `begin()`: the run's own cost, without start-up."""

    def __init__(self):
        self.seconds: dict[str, float] = defaultdict(float)
        self.cpu_from: float | None = None

    def begin(self) -> None:
        self.cpu_from = time.process_time()

    def stage(self, name: str) -> _Stage:
        """`with stages.stage(name):` adds the block's seconds to `name`'s."""
        return _Stage(self.seconds, name)

    def report(self) -> dict:
        cpu = {} if self.cpu_from is None else {"cpu_seconds": round(time.process_time() - self.cpu_from, 6)}
        return {
            **{f"{k}_seconds": round(v, 6) for k, v in self.seconds.items()},
            **cpu,
            "peak_rss_mb": round(peak_rss_mb(), 1),
        }


class _Stage:
    """The timer of one block (a plain class: a generator-based context manager costs several
    times more, and a process times a dozen blocks a tick)."""

    __slots__ = ("name", "seconds", "started")

    def __init__(self, seconds: dict[str, float], name: str):
        self.seconds, self.name = seconds, name

    def __enter__(self) -> None:
        self.started = time.perf_counter()

    def __exit__(self, *_) -> None:
        self.seconds[self.name] += time.perf_counter() - self.started
