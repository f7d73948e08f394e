"""Peak memory and CPU time of every process in a process tree, sampled from /proc while it runs
(VmHWM is the kernel's own high-water mark, so sampling late still sees the peak; CPU time is the
last value seen, so it misses at most one period at the end of a process)."""

from __future__ import annotations

import os
import threading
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


def high_water_mb(pid: int) -> float | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


TICKS_PER_SECOND = os.sysconf("SC_CLK_TCK")


def cpu_seconds(pid: int) -> float | None:
    """User plus system CPU time of `pid` so far."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / TICKS_PER_SECOND


class Sampler:
    """Samples the tree under `root` every `period` seconds until stopped; `peaks` maps roles to
    MB and `cpu` maps roles to CPU seconds."""

    def __init__(self, root: int, period: float = 0.1):
        self.root, self.period, self.peaks, self.cpu = root, period, {}, {}
        self.stopped = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        while not self.stopped.wait(self.period):
            for pid in descendants(self.root):
                name = role(pid)
                if not name:
                    continue
                mb, cpu = high_water_mb(pid), cpu_seconds(pid)
                if mb:
                    self.peaks[name] = max(self.peaks.get(name, 0.0), mb)
                if cpu is not None:
                    self.cpu[name] = max(self.cpu.get(name, 0.0), cpu)

    def stop(self) -> dict:
        self.stopped.set()
        self.thread.join()
        return dict(self.peaks)
