"""The agent process: claims robots with liveliness tokens (`agents.membership` decides which),
subscribes to the readings of each key group it steers robots in, and publishes its robots'
commands, one `commands` message a tick on its own key. Each pass hands every reading that came to
the Controller in one batch and publishes what it answers. It joins a run at any tick, adopts
robots no one steers (`adopt`), and releases its robots when it leaves (its tokens vanish with its
session)."""

from __future__ import annotations

import logging
import time
from contextlib import closing

import numpy as np
import zenoh

from tether import bus, laws
from tether.agents.controller import DEADLINE_SHARE, DEFAULT_DEADLINE, Contained, Controller, Steer, steps
from tether.agents.membership import Roster
from tether.errors import LawError, RunError, WireError
from tether.params import Params
from tether.profile import Stages
from tether.warm import Role, warm
from tether.wire import AgentStats, GroupChange, Rejection, Rejections, Status, claims, encode_batch, keys

log = logging.getLogger("tether.agent")
FULL_SCAN = 5e-3
"""The loop sleeps until the reading of its highest robot comes (its groups' readings come to one
`bus.Inbox`, told to wake the loop for that key alone): the world publishes a tick's readings in
robot order, so by then the others are in too. While idle it looks at the claims and the run's
status every FULL_SCAN seconds."""
CLAIMS_SETTLE = 1.0  # seconds to gather the claims that exist when an agent joins
MEMBERSHIP_EVERY = 0.25  # seconds between looks at who steers what


class Bus:
    """This agent's ends of the run: a readings subscriber per key group it steers robots in (all
    into one `bus.Inbox`), its commands publisher, and a claim token per run of its robots in a key
    group (`tether.wire.claims.runs`)."""

    def __init__(
        self,
        session: zenoh.Session,
        run: str,
        robots: int,
        agent: str,
        naming: int | None = None,
        adopt: bool = False,
        *,
        held: bus.Held,
    ):
        """`naming`: the run's first robots, whose count fixes the robot ids' width (None: `robots`);
        `adopt`: its claims are adopted ones (tether.wire.claims). Every declaration on `session`
        goes into `held`, the later ones too (subscribers, keys, claims): none outlives it."""
        self.session, self.run, self.robots, self.agent, self.adopt = session, run, robots, agent, adopt
        self.naming = robots if naming is None else naming
        self.inbox = held.enter_context(closing(bus.Inbox(capacity=4 * keys.GROUP)))
        self.groups: set[str] = set()
        self.declared: dict[str, list] = held.keep_keys(session, {})  # per group, its robots' reading keys
        self.steered: set[int] = set()
        self.commands = held.keep(bus.publisher(session, keys.agent_commands(run, agent)))
        self.tokens: dict[tuple[int, int], zenoh.LivelinessToken] = held.keep_all({})  # (first, last) -> its claim
        self.rids: list[str] = []
        self.keys: dict[str, int] = {}
        self.reading_keys: list[str] = []  # each robot's reading key
        self.grow(robots)

    def grow(self, robots: int) -> None:
        """Ids and reading keys of the robots up to `robots` (newcomers, §VII)."""
        for i in range(len(self.rids), robots):
            rid = keys.rid(i, self.naming)
            self.rids.append(rid)
            self.reading_keys.append(keys.reading(self.run, rid))
            self.keys[self.reading_keys[-1]] = i
        self.robots = max(self.robots, robots)

    def claim(self, robots: list[int]) -> None:
        """Subscribers for `robots`' key groups; `announce` declares their claims after."""
        self.steered.update(robots)
        self.resubscribe()

    def announce(self) -> None:
        """The claim tokens, last: the world may count a robot once its token is seen, and a tick
        with newcomers publishes its readings once they are claimed (world.node's await_claims),
        so every subscriber must be up before."""
        self.retoken()

    def release(self, robots: list[int]) -> None:
        for robot in robots:
            self.steered.discard(robot)
        self.retoken()
        used = {keys.group(self.rids[r]) for r in self.steered}
        for name in [g for g in self.groups if g not in used]:
            self.declared.pop(name, None)
            self.groups.discard(name)
            self.inbox.drop(keys.group_readings(self.run, name))

    def retoken(self) -> None:
        """One claim token per run of the robots steered here in a key group: the new runs'
        tokens first, then the old ones undeclared, so that a robot kept is never unclaimed."""
        wanted = claims.runs(self.steered)
        for first, last in wanted:
            if (first, last) not in self.tokens:
                key = keys.claim(self.run, self.rids[first], self.agent, self.adopt, self.rids[last])
                self.tokens[(first, last)] = self.session.liveliness().declare_token(key)
        for run in [run for run in self.tokens if run not in set(wanted)]:
            self.tokens.pop(run).undeclare()

    def resubscribe(self) -> None:
        """A readings subscriber on every key group with a robot steered here, and the group's
        reading keys declared, so that zenoh resolves each one's route once, not per message."""
        for name in sorted({keys.group(self.rids[r]) for r in self.steered} - self.groups):
            if name not in self.declared:
                members = [keys.reading(self.run, rid) for rid in self.rids if keys.group(rid) == name]
                bus.declare_keys(self.session, members, self.declared.setdefault(name, []))
            self.groups.add(name)
            self.inbox.subscribe(self.session, keys.group_readings(self.run, name))

    def highest(self) -> int | None:
        return max(self.steered, default=None)


def claimed(roster: Roster, watch, until: float) -> None:
    """Gather the claims and adopters that exist, from the history of liveliness subscribers, until
    the monotonic time `until`. (A liveliness get answered while another agent was declaring its
    tokens was seen to block for good, so the subscribers' history is used; any claim that comes
    later is settled by the smallest-id rule.)"""
    while time.monotonic() < until:
        for handler in watch:
            for sample in bus.drain(handler):
                roster.seen(str(sample.key_expr), sample.kind == zenoh.SampleKind.PUT, time.monotonic())
        time.sleep(0.01)


def ended(sample, ticks: int, rejections: Rejections) -> bool:
    """Whether a status says the run of `ticks` ticks is over."""
    try:
        status = Status.decode(sample.payload.to_bytes())
        return status.ticks == ticks and status.phase in ("done", "aborted")
    except WireError as exc:
        rejections.add(WireError(exc.reason, exc.detail, str(sample.key_expr)))
        return False


class Agent:
    """The loop around the Controller: membership, readings in, commands out."""

    def __init__(self, session: zenoh.Session, info, roster: Roster, controller: Controller, watch, held: bus.Held):
        self.session, self.info, self.roster, self.controller, self.watch = session, info, roster, controller, watch
        self.bus = Bus(session, info.run, info.known, roster.agent, info.robots, roster.adopt, held=held)
        self.yielded: set[int] = set()  # robots held here that another owns: steered, not answered
        self.rejections, self.readings, self.commands, self.stages = Rejections(log), 0, 0, Stages()

    def membership(self, settled: bool = False) -> None:
        """Take in the liveliness samples; release what another owns, claim what is free or dealt here."""
        now = time.monotonic()
        for handler in self.watch:
            for sample in bus.drain(handler):
                self.roster.seen(str(sample.key_expr), sample.kind == zenoh.SampleKind.PUT, now)
        lost = self.roster.to_release()
        if lost:
            self.bus.release(lost)
            self.roster.released(lost, now)
            log.info(
                "agent %s released %d robot(s) another owns or is dealt (%s), now steers %d",
                self.roster.agent,
                len(lost),
                ", ".join(self.bus.rids[r] for r in lost[:8]) + (", ..." if len(lost) > 8 else ""),
                len(self.roster.mine),
            )
            for robot in lost:
                self.controller.remove(self.bus.rids[robot])
        gained = self.roster.to_claim(now, settled)
        if gained:
            self.bus.claim(gained)
            self.roster.claimed(gained)
            for robot in gained:
                self.controller.add(self.bus.rids[robot])
            log.info(
                "agent %s claimed %d robot(s), now steers %d", self.roster.agent, len(gained), len(self.roster.mine)
            )
        if gained:
            self.bus.announce()
        self.yielded = {r for r in self.roster.mine if self.roster.owner(r) != self.roster.agent}

    def regroup(self, samples) -> None:
        """The world's decisions on joins and leaves: claim newcomers at once (as `membership`
        decides), release the robots that left."""
        now, changed = time.monotonic(), False
        for sample in samples:
            try:
                change = GroupChange.decode(sample.payload.to_bytes())
            except WireError as exc:
                self.rejections.add(WireError(exc.reason, exc.detail, str(sample.key_expr)))
                continue
            if not change.applied:
                continue
            changed = True
            self.bus.grow(change.robots)
            self.roster.grow(change.robots, now)
            self.controller.robots = self.bus.robots
            if change.kind == "leave" and self.roster.depart(change.robot):
                self.bus.release([change.robot])
                self.roster.released([change.robot], now)
                self.roster.unheld_since.pop(change.robot, None)
                self.controller.remove(self.bus.rids[change.robot])
                log.info("robot %d left the group; agent %s no longer steers it", change.robot, self.roster.agent)
        if changed:
            self.membership()

    def take(self) -> list:
        """The readings that came, sleeping until the highest robot's own comes (up to FULL_SCAN;
        once more if a tick's first readings came but not that one: the world was held up while
        it published them, and the tick is answered in one message rather than two)."""
        highest = self.bus.highest()
        if highest is None:
            time.sleep(FULL_SCAN)
            return self.bus.inbox.take()
        last = self.bus.reading_keys[highest]
        samples = self.bus.inbox.take(timeout=FULL_SCAN, until=last)
        if samples and not any(str(sample.key_expr) == last for sample in reversed(samples)):
            samples += self.bus.inbox.take(timeout=FULL_SCAN, until=last)
        return samples

    def steer(self, samples: list) -> None:
        items, where = [], []
        for sample in samples:
            key = str(sample.key_expr)
            robot = self.bus.keys.get(key)
            if robot is None:
                self.rejections.add(WireError(Rejection.UNKNOWN_ROBOT, "no robot of this run", key))
            elif robot in self.bus.steered:
                items.append((self.bus.rids[robot], sample.payload.to_bytes()))
                where.append((robot, key))
            # (any other robot of a group steered here belongs to another agent)
        if not items:
            return
        if not self.readings:
            self.stages.begin()  # the run's own cost starts with its first reading
        self.readings += len(items)
        with self.stages.stage("steering"):
            errors, places, ticks, steps = self.controller.answer(items)
        with self.stages.stage("publishing"):
            for (_, key), error in zip(where, errors):
                if error is not None:
                    self.rejections.add(WireError(error.reason, error.detail, key))
            answered = [(ticks[j], where[k][0], j) for j, k in enumerate(places) if where[k][0] not in self.yielded]
            for tick in sorted({tick for tick, _, _ in answered}):  # (one tick, but for an agent that fell behind)
                rows = [(robot, j) for t, robot, j in answered if t == tick]
                robots = np.array([robot for robot, _ in rows], dtype=np.int64)
                mine = steps if len(rows) == len(steps) else steps[[j for _, j in rows]]  # (mostly every row)
                self.bus.commands.put(encode_batch(tick, robots, mine, self.roster.agent))
            self.commands += len(answered)

    def stats(self) -> AgentStats:
        mine = [self.bus.rids[r] for r in sorted(self.roster.mine)]
        steer = self.controller.steer
        return AgentStats(
            self.roster.agent,
            mine,
            self.readings,
            self.commands,
            dict(self.rejections.counts),
            self.stages.report(),
            dict(steer.faults.held) if isinstance(steer, Contained) else {},
        )

    def close(self) -> None:
        self.bus.inbox.close()
        if isinstance(self.controller.steer, Contained):
            self.controller.steer.close()


def run_law(info, given: str | None) -> Steer:
    """The steering of the run's law (its info's `law`; none: tether's own in its params' mode):
    tether's own called as it is, any other `Contained` within DEADLINE_SHARE of the world's
    deadline. RunError, in one line, when `given` is another law, or this agent cannot load the
    run's law, or loads another version of it."""
    named = dict(info.law) or {"name": info.params.get("bound", "strict"), "version": "", "params": {}}
    name = named["name"]
    if given is not None and given != name:
        raise RunError(f"run {info.run!r} steers with law {name!r}, not {given!r}: this agent does not join")
    try:
        chosen = laws.choose(name, named["params"])
    except LawError as exc:
        raise RunError(
            f"run {info.run!r} steers with law {name!r}, which this agent cannot use: {exc.problem}"
        ) from None
    if named["version"] and chosen.version != named["version"]:
        raise RunError(
            f"run {info.run!r} steers with law {name!r} {named['version']}; this agent has version "
            f"{chosen.version}: it does not join"
        )
    if chosen.builtin:
        return steps
    deadline = DEADLINE_SHARE * info.deadline if info.deadline else DEFAULT_DEADLINE
    log.info("law %s %s %s, %g s per batch", chosen.name, chosen.version, chosen.params, deadline)
    return Contained(chosen, deadline)


def main(
    conf: zenoh.Config,
    run: str,
    robots: list[int] | None = None,
    agent: str | None = None,
    info_timeout: float = 30.0,
    orphan_timeout: float = 10.0,
    steer: Steer | None = None,
    adopt: bool = False,
    law: str | None = None,
    newcomers: bool = False,
) -> AgentStats:
    """Claim `robots` (all if None) that no one steers, or with `adopt` a share of the robots no
    one steers (within `robots` if given), and steer them with `steer` (default: the run's law,
    as its info names it) until the world says the run is over, or the world has been gone for
    `orphan_timeout` seconds. `law`: the law this agent means to steer with; RunError if it is
    not the run's. Robots that join the group (§VII) are claimed as the others are: by an agent
    of every robot or an adopter, or beside `robots` with `newcomers`; a robot that leaves is
    released."""
    keys.check_name(run)
    with bus.Held() as kept, bus.open_session(conf) as session:  # (closed first: see bus.Held)
        agent = agent or f"a{session.zid()}"
        keys.check_name(agent, "agent id")
        info = bus.fetch_info(session, run, info_timeout)
        if steer is None:
            steer = run_law(info, law)
        if isinstance(steer, Contained):
            kept.callback(steer.close)  # (its worker thread: closed with the loop, or by this)
        unknown = [r for r in robots or [] if not 0 <= r < info.known]
        if unknown:
            raise RunError(f"run {run!r} has {info.known} robots; no robot {unknown[0]}")
        wanted = None if robots is None else frozenset(robots)
        roster = Roster(run, info.known, agent, wanted, adopt, newcomers=newcomers, naming=info.robots)
        roster.departed.update(info.departed)
        regrouped = kept.keep(bus.subscriber(session, keys.regrouped(run), capacity=1024))
        fifo = zenoh.handlers.FifoChannel
        watch = [
            kept.keep(session.liveliness().declare_subscriber(keys.claims(run), fifo(bus.FIFO_CAPACITY), history=True)),
            kept.keep(session.liveliness().declare_subscriber(keys.adopters(run), fifo(1024), history=True)),
        ]
        token = kept.keep(session.liveliness().declare_token(keys.adopter(run, agent))) if adopt else None
        settled = time.monotonic() + CLAIMS_SETTLE  # (the claims' history gathers while the kernels load)
        warm(Role.AGENT, (info.dim,))  # the run's kernels, before the first tick's deadline
        claimed(roster, watch, settled)
        controller = Controller(Params.from_dict(info.params), agent, info.dim, steer, info.known)
        status = kept.keep(bus.subscriber(session, keys.status(run), capacity=1024))
        world = bus.Watch(session, keys.world_alive(run), orphan_timeout, info_timeout)
        kept.keep(world.sub)
        loop = Agent(session, info, roster, controller, watch, kept)  # (its inbox: closed after the loop, or by kept)
        loop.membership(settled=True)
        log.info("agent %s steers %d robots of run %s%s", agent, len(roster.mine), run, " (adopting)" if adopt else "")
        bus.settle()
        looked, returns = time.monotonic(), 0
        try:
            while True:
                samples = loop.take()
                changes = bus.drain(regrouped)  # before the readings: a newcomer's first reading
                if changes:  # comes after the decision that it joined (one session, in order)
                    loop.regroup(changes)
                loop.steer(samples)
                if time.monotonic() - looked >= MEMBERSHIP_EVERY:
                    loop.membership()
                    looked = time.monotonic()
                if any(ended(sample, info.ticks, loop.rejections) for sample in bus.drain(status)):
                    break
                if world.lost():
                    log.warning("the world of run %s is gone for %g s; leaving", run, orphan_timeout)
                    break
                if world.returns != returns:  # (a partition healed): its ticks go on from where it is
                    returns = world.returns
                    controller.restart()
                    log.info("the world of run %s is back; its robots' readings are taken from its tick", run)
        except KeyboardInterrupt:
            log.info("agent %s interrupted", agent)
        finally:
            loop.close()
        stats = loop.stats()
        if token is not None:  # the adopter leaves before it says its stats
            token.undeclare()
        session.put(keys.agent_stats(run, agent), stats.encode(), congestion_control=zenoh.CongestionControl.BLOCK)
        time.sleep(0.2)
        return stats
