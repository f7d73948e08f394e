"""`/monitor/events` as foxglove.Log: what a person scanning a run wants to see in a Log panel.
Link breaks, splits and reconnections, robots held still, rejected messages, agents joining and
leaving, bound violations and the run's phases. Repetitive kinds are thinned: the first few of
each, then every 1000th, so a misbehaving swarm cannot flood the log."""

from __future__ import annotations

from collections import Counter

import numpy as np

from monitor.foxglove import ERROR, INFO, WARNING, log

NAME = "tether.monitor"


def names(rids: list[str], robots, limit: int = 8) -> str:
    robots = sorted(robots)
    shown = ", ".join(rids[r] for r in robots[:limit])
    return shown + (f" and {len(robots) - limit} more" if len(robots) > limit else "")


class Events:
    def __init__(self, rids: list[str], first: int = 20, every: int = 1000):
        self.rids, self.first, self.every = rids, first, every
        self.seen: Counter = Counter()
        self.held = np.zeros(0, dtype=np.int64)
        self.components = 1
        self.rejected = 0
        self.agents: Counter = Counter()

    def _thin(self, kind: str, first: int | None = None) -> bool:
        self.seen[kind] += 1
        n = self.seen[kind]
        return n <= (self.first if first is None else first) or n % self.every == 0

    def state(self, ns: int, tick: int, broken: np.ndarray, components: int, held: np.ndarray,
              rejected: int) -> list[dict]:
        out = []
        if len(broken) and self._thin("break"):
            pairs = ", ".join(f"{self.rids[i]}-{self.rids[j]}" for i, j in broken[:8].tolist())
            more = f" and {len(broken) - 8} more" if len(broken) > 8 else ""
            out.append(log(ns, WARNING, f"tick {tick}: {len(broken)} link(s) broke: {pairs}{more}", "monitor/links"))
        if components > 1 and self.components <= 1:
            out.append(log(ns, ERROR, f"tick {tick}: the group is disconnected ({components} components)",
                           "monitor/connectivity"))
        elif components <= 1 < self.components:
            out.append(log(ns, INFO, f"tick {tick}: the group is connected again", "monitor/connectivity"))
        self.components = components
        if not np.array_equal(held, self.held) and self._thin("held"):
            text = (f"tick {tick}: {len(held)} robot(s) held still: {names(self.rids, held.tolist())}" if len(held)
                    else f"tick {tick}: no robot held still any more")
            out.append(log(ns, WARNING if len(held) else INFO, text, "world/held"))
        self.held = held
        if rejected > self.rejected and self._thin("rejected"):
            out.append(log(ns, WARNING, f"tick {tick}: {rejected} message(s) rejected so far "
                                        f"(+{rejected - self.rejected})", "world/rejected"))
        self.rejected = max(self.rejected, rejected)
        return out

    def violation(self, ns: int, v) -> list[dict]:
        if not self._thin(f"violation/{v.robot}", first=5):
            return []
        return [log(ns, ERROR, f"tick {v.tick}: {v.rid} (agent {v.agent}) commanded a step of {v.length:.6g}, "
                               f"over the bound of its reading (bound mode {v.bound})", "monitor/audit")]

    def claims(self, ns: int, changes: dict[str, tuple[list[int], list[int]]]) -> list[dict]:
        """`changes`: agent -> (robots claimed, robots released) in one batch of liveliness samples."""
        out = []
        for agent, (claimed, released) in sorted(changes.items()):
            if claimed:
                verb = "joined and claimed" if self.agents[agent] == 0 else "claimed"
                out.append(log(ns, INFO, f"agent {agent} {verb} {len(claimed)} robot(s): "
                                         f"{names(self.rids, claimed)}", "agents"))
            self.agents[agent] += len(claimed) - len(released)
            if released:
                left = " and left" if self.agents[agent] <= 0 else ""
                out.append(log(ns, WARNING if left else INFO, f"agent {agent} released {len(released)} robot(s)"
                                                              f"{left}: {names(self.rids, released)}", "agents"))
        return out

    def stats(self, ns: int, stats) -> list[dict]:
        rejected = sum(stats.rejected.values())
        return [log(ns, WARNING if rejected else INFO, f"agent {stats.agent} reported {stats.readings} readings, "
                                                       f"{stats.commands} commands, {rejected} rejected",
                    "agents")]

    def status(self, ns: int, status) -> list[dict]:
        if status.phase == "running" and self._thin("running", first=1):
            return [log(ns, INFO, f"run started ({status.live} robots with a live controller)", "world")]
        if status.phase == "done":
            return [log(ns, INFO, f"run done at tick {status.tick} in {status.seconds:.1f} s, "
                                  f"{status.held_steps} held steps", "world")]
        if status.phase == "aborted":
            return [log(ns, ERROR, f"run aborted at tick {status.tick}: {status.reason}", "world")]
        return []

    def rejection(self, ns: int, error) -> list[dict]:
        if not self._thin(f"monitor-rejected/{error.reason}"):
            return []
        return [log(ns, WARNING, f"monitor dropped a message: {error}", "monitor/rejected")]
