"""What goes on `/monitor/events` (a Log panel): what a person scanning a run wants to see.
Link breaks, splits and reconnections, robots held still, rejected messages, agents joining and
leaving, bound violations and the run's phases. Repetitive kinds are thinned: the first few of
each, then every 1000th, so a misbehaving swarm cannot flood the log."""

from __future__ import annotations

from collections import Counter

import numpy as np

from tether.monitor.log.records import ERROR, INFO, WARNING, Event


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

    def state(self, tick: int, broken: np.ndarray, components: int, held: np.ndarray, rejected: int) -> list[Event]:
        out = []
        if len(broken) and self._thin("break"):
            pairs = ", ".join(f"{self.rids[i]}-{self.rids[j]}" for i, j in broken[:8].tolist())
            more = f" and {len(broken) - 8} more" if len(broken) > 8 else ""
            out.append(Event(WARNING, f"tick {tick}: {len(broken)} link(s) broke: {pairs}{more}", "monitor/links"))
        if components > 1 and self.components <= 1:
            out.append(
                Event(
                    ERROR, f"tick {tick}: the group is disconnected ({components} components)", "monitor/connectivity"
                )
            )
        elif components <= 1 < self.components:
            out.append(Event(INFO, f"tick {tick}: the group is connected again", "monitor/connectivity"))
        self.components = components
        if not np.array_equal(held, self.held) and self._thin("held"):
            text = (
                f"tick {tick}: {len(held)} robot(s) held still: {names(self.rids, held.tolist())}"
                if len(held)
                else f"tick {tick}: no robot held still any more"
            )
            out.append(Event(WARNING if len(held) else INFO, text, "world/held"))
        self.held = held
        if rejected > self.rejected and self._thin("rejected"):
            out.append(
                Event(
                    WARNING,
                    f"tick {tick}: {rejected} message(s) rejected so far (+{rejected - self.rejected})",
                    "world/rejected",
                )
            )
        self.rejected = max(self.rejected, rejected)
        return out

    def violation(self, v) -> list[Event]:
        if not self._thin(f"violation/{v.robot}", first=5):
            return []
        return [
            Event(
                ERROR,
                f"tick {v.tick}: {v.rid} (agent {v.agent}) commanded a step of {v.length:.6g}, "
                f"over the bound of its reading (bound mode {v.bound})",
                "monitor/audit",
            )
        ]

    def claims(
        self, changes: dict[str, tuple[list[int], list[int]]], adopted: dict[str, list[int]], tick: int
    ) -> list[Event]:
        """`changes`: agent -> (robots claimed, robots released) in one batch of liveliness samples;
        `adopted`: the claimed robots no one held since an agent left them; `tick`: the latest
        state's (-1 before tick 0)."""
        at = "before tick 0" if tick < 0 else f"at tick {tick}"
        out = []
        for agent, (claimed, released) in sorted(changes.items()):
            taken = [r for r in claimed if r not in adopted.get(agent, [])]
            joined = self.agents[agent] == 0
            if taken:
                verb = "joined and claimed" if joined else "claimed"
                out.append(
                    Event(INFO, f"agent {agent} {verb} {len(taken)} robot(s) {at}: {names(self.rids, taken)}", "agents")
                )
            if adopted.get(agent):
                verb = "joined and adopted" if joined and not taken else "adopted"
                robots = adopted[agent]
                out.append(
                    Event(
                        INFO, f"agent {agent} {verb} {len(robots)} robot(s) {at}: {names(self.rids, robots)}", "agents"
                    )
                )
            self.agents[agent] += len(claimed) - len(released)
            if released:
                left = " and left" if self.agents[agent] <= 0 else ""
                out.append(
                    Event(
                        WARNING if left else INFO,
                        f"agent {agent} released {len(released)} robot(s){left} {at}: {names(self.rids, released)}",
                        "agents",
                    )
                )
        return out

    def stats(self, stats) -> list[Event]:
        rejected = sum(stats.rejected.values())
        return [
            Event(
                WARNING if rejected else INFO,
                f"agent {stats.agent} reported {stats.readings} readings, "
                f"{stats.commands} commands, {rejected} rejected",
                "agents",
            )
        ]

    def status(self, status) -> list[Event]:
        if status.phase == "running" and self._thin("running", first=1):
            return [Event(INFO, f"run started ({status.live} robots with a live controller)", "world")]
        if status.phase == "done":
            held = (
                f"{status.held_steps} held steps: the trajectory is not the seed's (a command later than the "
                "deadline, or a robot with no controller)"
                if status.held_steps
                else "no held step"
            )
            text = f"run done at tick {status.tick} in {status.seconds:.1f} s, {held}"
            return [Event(WARNING if status.held_steps else INFO, text, "world")]
        if status.phase == "aborted":
            return [Event(ERROR, f"run aborted at tick {status.tick}: {status.reason}", "world")]
        return []

    def rejection(self, error) -> list[Event]:
        if not self._thin(f"monitor-rejected/{error.reason}"):
            return []
        return [Event(WARNING, f"monitor dropped a message: {error}", "monitor/rejected")]

    def group(self, change) -> list[Event]:
        """A robot joined or left the group, or the world refused it (§VII)."""
        who = f"robot {self.rids[change.robot]}" if 0 <= change.robot < len(self.rids) else "a robot"
        if change.applied:
            where = f" at {[round(x, 3) for x in change.position.tolist()]}" if change.kind == "join" else ""
            verb = "joined the group" if change.kind == "join" else "left the group"
            text = f"tick {change.tick}: {who} {verb}{where} ({change.members} robots; asked by {change.source})"
            return [Event(INFO, text, "world/group")]
        why = f"{change.reason}: {change.detail}; asked by {change.source}"
        text = f"tick {change.tick}: {change.kind} of {who} refused ({why})"
        return [Event(WARNING, text, "world/group")]

    def target(self, change) -> list[Event]:
        where = [round(x, 3) for x in change.target.tolist()]
        if change.accepted:
            return [
                Event(
                    INFO, f"tick {change.tick}: the leader heads for {where} (set by {change.source})", "world/target"
                )
            ]
        return [
            Event(
                WARNING,
                f"tick {change.tick}: target {where} from {change.source} refused: {change.reason}",
                "world/target",
            )
        ]

    def arrived(self, tick: int, target) -> list[Event]:
        return [
            Event(
                INFO,
                f"tick {tick}: the leader reached its target {[round(x, 3) for x in target.tolist()]}",
                "world/target",
            )
        ]

    def viewer(self, source: str, text: str, refused: bool = False) -> list[Event]:
        return [Event(WARNING if refused else INFO, f"{source} {text}", "live")]
