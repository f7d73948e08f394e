"""Peak memory of every process in a process tree, sampled from /proc while it runs (VmHWM is
the kernel's own high-water mark, so sampling late still sees the peak), and the monitor's
resident memory over time (VmRSS), from which `growth` tells how it grows per tick."""

from __future__ import annotations

import statistics
import threading
import time
from pathlib import Path


def children() -> dict[int, list[int]]:
    tree: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        tree.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    return tree


def descendants(root: int) -> list[int]:
    tree, found, todo = children(), [], [root]
    while todo:
        pid = todo.pop()
        found.append(pid)
        todo.extend(tree.get(pid, []))
    return found


def role(pid: int) -> str | None:
    try:
        args = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
    except OSError:
        return None
    text = b" ".join(args).decode(errors="replace")
    for name in ("world", "agent", "monitor", "router"):
        if f"-m tether {name}" in text:
            return name if name != "agent" else f"agent:{pid}"
    if "multiprocessing.spawn" in text:
        return f"monitor-worker:{pid}"
    return None


def high_water_mb(pid: int, field: str = "VmHWM") -> float | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith(f"{field}:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def growth(series: list[tuple[float, float]], start: float, end: float, rate: float) -> float | None:
    """MB per tick of a process's RSS (t seconds since launch, MB) between `start` and `end` s after
    launch (least-squares slope, in MB/s, over `rate` ticks/s); None with fewer than 4 samples."""
    inside = [(t, mb) for t, mb in series if start <= t <= end]
    if len(inside) < 4 or not rate:
        return None
    slope = statistics.linear_regression([t for t, _ in inside], [mb for _, mb in inside]).slope
    return slope / rate


class Sampler:
    """Samples the tree under `root` every `period` seconds until stopped; `peaks` maps roles to MB."""

    def __init__(self, root: int, period: float = 0.25):
        self.root, self.period = root, period
        self.peaks: dict[str, float] = {}
        self.series: list[tuple[float, float]] = []  # (seconds since start, the monitor's VmRSS MB)
        self.started = time.perf_counter()
        self.stopped = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        while not self.stopped.wait(self.period):
            for pid in descendants(self.root):
                name, mb = role(pid), high_water_mb(pid)
                if name and mb:
                    self.peaks[name] = max(self.peaks.get(name, 0.0), mb)
                if name == "monitor" and (now := high_water_mb(pid, "VmRSS")):
                    self.series.append((time.perf_counter() - self.started, now))

    def stop(self) -> dict:
        self.stopped.set()
        self.thread.join()
        return dict(self.peaks)
