"""What `make bench` runs at each swarm size: its ticks, the targets docs/performance.md states,
where the log is decimated, and which rate each variant is ranked by."""

from __future__ import annotations

TICKS = {32: 400, 256: 300, 1024: 300, 10000: 60}  # long enough that the first ticks do not weigh
TARGETS = {32: 0.6, 256: 0.5, 1024: 0.5, 10000: 0.5}  # tether ÷ ceiling targets (docs/performance.md)
DECIMATE_FROM = 5000  # from this size on, the per-robot mirror and /scene are recorded every 10th tick
SIM_TICKS = {32: 4633}  # `tether sim paper` runs the whole course

# A tether run's rate counts until the monitor has taken in the final status, not only until the
# world has finished: a monitor that falls behind would hold a longer run back (BLOCK congestion control)
RATE = {"tether": "recorded_ticks_per_second", "lean": "recorded_ticks_per_second"}
OPTIONAL = ("work", "lean_ceiling")  # runs without a rate, and the lean ceiling, which needs its own build
LEAN = ["--no-mirror", "--every", "10"]  # the lean log: no per-robot mirror, /scene every 10th tick
VARIANTS = ("tether", "lean", "bare", "ceiling", "lean_ceiling", "floor", "sim", "work")


def ticks_for(robots: int, quick: bool) -> int:
    ticks = TICKS.get(robots, max(5, 30000 // robots))
    return max(3, ticks // 4) if quick else ticks


def every(robots: int) -> int:
    """The ticks between recorded /scene frames at this size (1: every tick)."""
    return 10 if robots >= DECIMATE_FROM else 1
