"""The agent process: claims robots with liveliness tokens, subscribes to each one's readings and
publishes its commands. Each pass drains every owned robot's readings, hands them to the
Controller in one batch, and publishes what it answers."""

from __future__ import annotations

import logging
import time

import zenoh

from tether import bus
from tether.agents.controller import Controller, Steer, steps
from tether.errors import RunError, WireError
from tether.params import Params
from tether.profile import Stages
from tether.wire import AgentStats, Rejections, Status, keys

log = logging.getLogger("tether.agent")
FULL_SCAN = 5e-3
SCAN_PER_ROBOT = 20e-6
"""The loop sleeps until its last robot's reading arrives (a `bus.Pump` on that one subscriber):
the world publishes a tick's readings in robot order, so by then the others are in too, and the
whole tick is steered as one batch. While idle it also looks at every robot's readings every
max(FULL_SCAN, SCAN_PER_ROBOT × robots) seconds, and at the run's status every FULL_SCAN."""
CLAIMS_SETTLE = 1.0  # seconds to gather the claims that exist when an agent joins


class Robot:
    """The bus ends of one robot steered here: its reading subscriber, command publisher and claim."""

    def __init__(self, session: zenoh.Session, run: str, rid: str):
        self.rid = rid
        self.readings = bus.subscriber(session, keys.reading(run, rid), capacity=1024)
        self.commands = bus.publisher(session, keys.command(run, rid))
        self.token = None

    def claim(self, session: zenoh.Session, run: str, agent: str) -> None:
        self.token = session.liveliness().declare_token(keys.claim(run, self.rid, agent))

    def release(self) -> None:
        for entity in (self.token, self.readings, self.commands):
            if entity is not None:
                entity.undeclare()


def claimed(rivals, seconds: float = CLAIMS_SETTLE) -> dict[str, set[str]]:
    """Current claims, robot id -> claimant agents, from the history of a liveliness subscriber
    on the run's claims. (A liveliness get answered while another agent was declaring its tokens
    was seen to block for good, so the subscriber's history is used; any claim that comes later is
    settled by the smallest-id rule.)"""
    holders: dict[str, set[str]] = {}
    until = time.monotonic() + seconds
    while time.monotonic() < until:
        for sample in bus.drain(rivals):
            key = keys.parse(str(sample.key_expr))
            if key is not None and key.kind == keys.CLAIM:
                agents = holders.setdefault(key.rid, set())
                (agents.add if sample.kind == zenoh.SampleKind.PUT else agents.discard)(key.name)
        time.sleep(0.01)
    return holders


def ended(sample, rejections: Rejections) -> bool:
    try:
        return Status.decode(sample.payload.to_bytes()).phase in ("done", "aborted")
    except WireError as exc:
        rejections.add(WireError(exc.reason, exc.detail, str(sample.key_expr)))
        return False


def main(
    conf: zenoh.Config,
    run: str,
    robots: list[int] | None = None,
    agent: str | None = None,
    info_timeout: float = 30.0,
    orphan_timeout: float = 10.0,
    steer: Steer = steps,
) -> AgentStats:
    """Claim `robots` (all if None) and steer them with `steer` until the world says the run is
    over, or the world has been gone for `orphan_timeout` seconds."""
    keys.check_name(run)
    with bus.open_session(conf) as session:
        agent = agent or f"a{session.zid()}"
        keys.check_name(agent, "agent id")
        info = bus.fetch_info(session, run, info_timeout)
        wanted = list(range(info.robots)) if robots is None else robots
        unknown = [r for r in wanted if not 0 <= r < info.robots]
        if unknown:
            raise RunError(f"run {run!r} has {info.robots} robots; no robot {unknown[0]}")
        rivals = session.liveliness().declare_subscriber(
            keys.claims(run), zenoh.handlers.FifoChannel(bus.FIFO_CAPACITY), history=True
        )
        taken = claimed(rivals)
        mine: dict[str, Robot] = {}
        controller = Controller(Params.from_dict(info.params), agent, info.dim, steer)
        for index in wanted:
            rid = keys.rid(index, info.robots)
            if taken.get(rid):
                log.warning("robot %s is already claimed by %s; leaving it", rid, sorted(taken[rid]))
                continue
            mine[rid] = Robot(session, run, rid)
            controller.add(rid)
        status = bus.subscriber(session, keys.status(run), capacity=1024)
        world = bus.Watch(session, keys.world_alive(run), orphan_timeout, info_timeout)
        for robot in mine.values():
            robot.claim(session, run, agent)
        log.info("agent %s steers %d robots of run %s", agent, len(mine), run)
        bus.settle()
        rejections, readings, commands, stages = Rejections(log), 0, 0, Stages()
        last, bell, scan = None, None, 0.0
        try:
            while True:
                if mine and (last is None or mine.get(last.rid) is not last):  # ids are zero-padded: the highest index
                    if bell is not None:
                        bell.close()
                    last = mine[max(mine)]
                    bell = bus.Pump(last.readings, name="tether-bell")
                if bell is None:  # no robot left to steer: just watch the run's end
                    waiting = []
                    time.sleep(FULL_SCAN)
                else:
                    waiting = bell.take(timeout=FULL_SCAN)
                pending = []
                if waiting or time.monotonic() >= scan:
                    pending = [
                        (robot, sample)
                        for robot in mine.values()
                        if robot is not last
                        for sample in bus.drain(robot.readings)
                    ] + [(last, s) for s in waiting]
                    scan = time.monotonic() + max(FULL_SCAN, SCAN_PER_ROBOT * len(mine))
                if pending:
                    if not readings:
                        stages.begin()  # the run's own cost starts with its first reading
                    readings += len(pending)
                    with stages.stage("steering"):
                        results = controller.handle(
                            [(robot.rid, sample.payload.to_bytes()) for robot, sample in pending]
                        )
                    with stages.stage("publishing"):
                        for (robot, sample), result in zip(pending, results):
                            if isinstance(result, WireError):
                                rejections.add(WireError(result.reason, result.detail, str(sample.key_expr)))
                                continue
                            robot.commands.put(result)
                            commands += 1
                for sample in bus.drain(rivals):
                    key = keys.parse(str(sample.key_expr))
                    if key is not None and key.rid in mine and key.name < agent and sample.kind == zenoh.SampleKind.PUT:
                        log.warning("robot %s is also claimed by %s, which owns it; releasing", key.rid, key.name)
                        mine.pop(key.rid).release()
                        controller.remove(key.rid)
                if any(ended(sample, rejections) for sample in bus.drain(status)):
                    break
                if world.lost():
                    log.warning("the world of run %s is gone for %g s; leaving", run, orphan_timeout)
                    break
        except KeyboardInterrupt:
            log.info("agent %s interrupted", agent)
        finally:
            if bell is not None:
                bell.close()
        stats = AgentStats(agent, sorted(mine), readings, commands, dict(rejections.counts), stages.report())
        session.put(keys.agent_stats(run, agent), stats.encode(), congestion_control=zenoh.CongestionControl.BLOCK)
        time.sleep(0.2)
        return stats
