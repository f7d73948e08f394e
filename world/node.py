"""The world process: publishes each robot's reading on its own key, waits for the commands of
that tick (up to a deadline), applies them all at once and publishes the true state. It starts at
tick 0, or at a tick a monitor's log recorded (`Resume`: a world that crashed, taken up again)."""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from contextlib import closing
from dataclasses import dataclass, replace

import numpy as np
import zenoh

from tether import bus
from tether.errors import Incomplete, RunError, WireError
from tether.model import WorldState, fit, initial, observation, present, regroup, retarget, setup, transition
from tether.model.course import check_target
from tether.model.group import Decision, Refusal
from tether.profile import Stages
from tether.warm import Role, warm
from tether.wire import (
    GroupChange,
    GroupRequest,
    Recorded,
    Rejections,
    RunInfo,
    State,
    Status,
    Target,
    TargetChange,
    encode_readings,
    keys,
)
from tether.wire.codec import Rejection
from tether.wire.messages import JOIN
from tether.world.referee import Claims, Collector

log = logging.getLogger("tether.world")
OWNER_WAIT = 1.0  # seconds a world waits for another world of its run to answer before it serves it
SERVICE_EVERY = 5e-3  # seconds between looks at queries and claims while a tick waits for its commands
LAG = 8  # ticks a monitor the world waits for may be behind: tick k starts once it has recorded k - LAG
DECLARE_BURST = 256  # robots whose publishers the world declares between two looks at info queries
LAG_WARN_EVERY = 10.0  # seconds between warnings while the world waits for a monitor


@dataclass(frozen=True)
class Timing:
    deadline: float = 1.0  # seconds a tick waits for its commands
    start_timeout: float = 30.0  # seconds to wait for every robot to have a live controller
    monitors: int = 0  # monitors to wait for before tick 0
    linger: float = 0.3  # seconds to keep the session open after the last message
    drain_timeout: float = 600.0  # seconds to wait for the monitors to take in the whole run
    rate: float | None = None  # ticks per second at most (None: as fast as the commands come)
    join_wait: float = 5.0  # seconds a tick with newcomers waits for their claims (then they hold)
    lag: int = LAG  # with monitors: tick k starts once every monitor that records has recorded k - lag


@dataclass(frozen=True, eq=False)
class Resume:
    """Where a resumed run starts: the model's state at that tick, the robots held in the step
    that led there and the held steps so far (as the log recorded them), and the log's name."""

    state: WorldState
    held: np.ndarray
    held_steps: int
    log: str


class World:
    """The world's I/O around the pure model; one instance per run."""

    def __init__(
        self,
        session: zenoh.Session,
        scenario,
        run: str,
        ticks: int,
        seed: int,
        timing: Timing,
        held: bus.Held,
        resumed: dict | None = None,
    ):
        """Every declaration on `session` goes into `held` as it is made (`grow`'s later ones
        too): an error half-way through construction leaves none behind."""
        self.session, self.scenario, self.run, self.ticks, self.timing = session, scenario, run, ticks, timing
        self.setup = setup(scenario, seed)
        n = scenario.robots
        self.rids = [keys.rid(i, n) for i in range(n)]
        self.info = RunInfo(
            run,
            n,
            scenario.dim,
            ticks,
            self.setup.seed,
            scenario.params.to_dict(),
            scenario.to_dict(),
            str(session.zid()),
            dict(resumed or {}),
            scenario.law.describe(),
            0.0 if math.isinf(timing.deadline) else timing.deadline,  # 0: none (the world waits for every answer)
        )
        self.claims = Claims(run, n)
        self.rejections = Rejections(log)
        self.monitors: set[str] = set()
        self.recorded: dict[str, int] = {}  # the last tick each live monitor said it recorded
        self.lag_max = 0  # the most ticks a monitor the world waits for was behind a tick's start
        self.held_steps = 0
        self.stages = Stages()
        self.routes = {keys.command(run, rid): i for i, rid in enumerate(self.rids)}
        self.readings = held.keep_all([])
        self.state_pub = held.keep(bus.publisher(session, keys.state(run)))
        self.status_pub = held.keep(bus.publisher(session, keys.status(run)))
        # the agents' commands of a tick, and any robot's own (an external controller's); its thread
        # closed after the run, or on an error's way out
        self.commands = held.enter_context(closing(bus.Inbox()))
        self.commands.subscribe(session, keys.agents_commands(run))
        self.commands.subscribe(session, keys.commands(run))
        fifo = zenoh.handlers.FifoChannel
        self.liveliness = held.keep(
            session.liveliness().declare_subscriber(keys.claims(run), fifo(bus.FIFO_CAPACITY), history=True)
        )
        self.monitor_tokens = held.keep(
            session.liveliness().declare_subscriber(keys.monitors(run), fifo(1024), history=True)
        )
        self.queries = held.keep(session.declare_queryable(keys.info(run), fifo(1024)))
        self.targets = held.keep(bus.subscriber(session, keys.targets(run), capacity=1024))
        self.recorded_sub = held.keep(bus.subscriber(session, keys.recordeds(run), capacity=1024))
        self.target_pub = held.keep(bus.publisher(session, keys.retargeted(run)))
        self.requests = held.keep(bus.subscriber(session, keys.requests(run), capacity=1024))
        self.group_pub = held.keep(bus.publisher(session, keys.regrouped(run)))
        self.decisions: list[Decision] = []
        self.scheduled_done = -1  # the tick whose scheduled joins and leaves are applied already
        self.token = held.keep(session.liveliness().declare_token(keys.world_alive(run)))
        # the robots' publishers last, in bursts, the info query answered between them: the agents
        # and the monitor declare their own keys while the world declares its (docs/performance.md).
        # The robots' own command keys are not declared: only a robot's own controller puts on
        # them (agents send one batch a tick), and 10,000 declarations cost more than its routes
        for start in range(0, n, DECLARE_BURST):
            self.readings.extend(
                bus.publisher(session, keys.reading(run, rid)) for rid in self.rids[start : start + DECLARE_BURST]
            )
            self.service()

    def check_owner(self, timeout: float = OWNER_WAIT) -> None:
        """Raise RunError if another world serves this run. Asked once this world answers the info
        query too (it answers while it asks): two worlds that started together both see both, and
        the one with the smaller id keeps the run. Only worlds this session can reach are seen:
        across a partition two worlds can both start (docs/protocol.md)."""
        replies, until, others = (bus.ask(self.session, self.run, timeout), time.monotonic() + timeout, set())
        while time.monotonic() < until + 0.5:
            self.service()
            try:
                reply = replies.try_recv()
            except zenoh.ZError:  # every reply is in
                break
            if reply is None:
                time.sleep(2e-3)
            elif reply.ok is not None:
                try:
                    others.add(RunInfo.decode(reply.ok.payload.to_bytes()).world)
                except WireError:
                    continue
        others.discard(self.info.world)
        if others and min(others) < self.info.world:
            raise RunError(
                f"run {self.run!r} is also served by world {min(others)}, which keeps it: choose another --run name"
            )

    def service(self, collector: Collector | None = None) -> bool:
        """Answer info queries and track claims; True if anything happened."""
        busy = False
        for query in bus.drain(self.queries):
            query.reply(keys.info(self.run), self.info.encode())
            busy = True
        for sample in bus.drain(self.liveliness):
            self.claim(sample, collector)
            busy = True
        for sample in bus.drain(self.monitor_tokens):
            key = keys.parse(str(sample.key_expr))
            if key is not None and key.kind == keys.Kind.MONITOR:
                (self.monitors.add if sample.kind == zenoh.SampleKind.PUT else self.monitors.discard)(key.name)
                if sample.kind != zenoh.SampleKind.PUT:
                    self.recorded.pop(key.name, None)
            busy = True
        for sample in bus.drain(self.recorded_sub):
            self.on_recorded(str(sample.key_expr), sample.payload.to_bytes())
            busy = True
        return busy

    def on_recorded(self, key_expr: str, payload: bytes) -> None:
        key = keys.parse(key_expr)
        try:
            if key is None or key.kind != keys.Kind.RECORDED:
                raise WireError(Rejection.UNKNOWN_KEY, "not a monitor's recorded key", key_expr)
            tick = Recorded.decode(payload).tick
        except WireError as exc:
            self.rejections.add(WireError(exc.reason, exc.detail, key_expr))
            return
        if key.name in self.monitors:  # (a monitor's last word may come after its token has gone)
            self.recorded[key.name] = max(tick, self.recorded.get(key.name, tick))

    def keep_up(self, tick: int) -> None:
        """With --monitors, start `tick` only once every live monitor that records has recorded
        tick − lag: a monitor slower than the world holds the run back by `lag` ticks at most, so
        what waits in its queues stays bounded (docs/protocol.md, "Tick semantics"). A monitor
        counts from the first tick it says it recorded; one that leaves is no longer waited for."""
        if not self.timing.monitors:
            return
        self.service()
        idle, warned = bus.Idle(high=1e-3), time.monotonic()
        while behind := {m: t for m, t in self.recorded.items() if t < tick - self.timing.lag}:
            if time.monotonic() - warned > LAG_WARN_EVERY:
                log.warning("tick %d waits for monitors %s (recorded ticks %s)", tick, sorted(behind), behind)
                warned = time.monotonic()
            idle.busy() if self.service() else idle.wait()
        if self.recorded:
            self.lag_max = max(self.lag_max, tick - min(self.recorded.values()))

    def claim(self, sample, collector: Collector | None) -> None:
        robots = self.claims.change(str(sample.key_expr), sample.kind == zenoh.SampleKind.PUT)
        if collector is not None:
            for robot in robots:
                collector.claimed(robot)

    def status(self, phase: str, tick: int, reason: str = "", seconds: float = 0.0) -> Status:
        status = Status(
            phase,
            tick,
            self.ticks,
            self.claims.live(),
            self.held_steps,
            dict(self.rejections.counts),
            reason,
            seconds,
            {**self.stages.report(), "monitor_lag_max": self.lag_max},
        )
        self.status_pub.put(status.encode())
        return status

    def wait_for_start(self, tick: int = 0, robots: int | None = None) -> None:
        """Until every robot (of `robots` present) has a live controller and the expected
        monitors are up, or timeout."""
        idle, until, announced = bus.Idle(high=5e-3), time.monotonic() + self.timing.start_timeout, 0.0
        n = self.scenario.robots if robots is None else robots
        while self.claims.live() < n or len(self.monitors) < self.timing.monitors:
            if time.monotonic() > until:
                log.warning(
                    "start timeout: %d of %d robots have a live controller, %d of %d monitors; "
                    "starting anyway, unclaimed robots stay still",
                    self.claims.live(),
                    n,
                    len(self.monitors),
                    self.timing.monitors,
                )
                return
            if time.monotonic() > announced:
                self.status("waiting", tick)
                announced = time.monotonic() + 0.5
            idle.busy() if self.service() else idle.wait()
        log.info("all %d robots have a live controller; starting", n)

    def wait_for_monitors(self) -> None:
        """Keep the session open until every monitor has taken in the run and left (or timeout):
        closing it earlier would drop what a lagging monitor's back-pressure still holds here."""
        idle, until = bus.Idle(high=5e-3), time.monotonic() + self.timing.drain_timeout
        while self.monitors and time.monotonic() < until:
            idle.busy() if self.service() else idle.wait()
        if self.monitors:
            log.warning(
                "monitors %s still recording after %g s; closing", sorted(self.monitors), self.timing.drain_timeout
            )

    def collect(self, tick: int, members: np.ndarray | None = None) -> Collector:
        collector = Collector(self.run, tick, self.scenario.dim, self.claims, self.routes, members)
        until = time.monotonic() + self.timing.deadline
        self.service(collector)
        while not collector.complete:
            left = until - time.monotonic()
            if left <= 0:
                break
            samples = self.commands.take(timeout=min(SERVICE_EVERY, left))  # sleeps until commands come
            if samples:  # the claims first: a new claimant's first commands may come with its token
                for sample in bus.drain(self.liveliness):
                    self.claim(sample, collector)
            for exc in collector.judge([(str(s.key_expr), s.payload.to_bytes()) for s in samples]):
                self.rejections.add(exc)
            if not samples:
                self.service(collector)
        return collector

    def retarget(self, state: WorldState) -> WorldState:
        """Apply the targets that came since the last tick, in order, from this tick on; publish
        the decision on each (applied, or refused and why)."""
        for sample in bus.drain(self.targets):
            try:
                wanted = Target.decode(sample.payload.to_bytes())
            except WireError as exc:
                self.rejections.add(WireError(exc.reason, exc.detail, str(sample.key_expr)))
                continue
            course = self.setup.course
            try:
                if course is None:
                    raise ValueError("this run has no leader to steer")
                point = check_target(wanted.target, self.scenario.dim, course.arena)
            except ValueError as exc:
                log.warning(
                    "target %s from %s refused at tick %d: %s", wanted.target.tolist(), wanted.source, state.tick, exc
                )
                self.target_pub.put(TargetChange(state.tick, wanted.target, False, str(exc), wanted.source).encode())
                continue
            state = retarget(self.setup, state, point)
            log.info("target %s from %s applied at tick %d", point.tolist(), wanted.source, state.tick)
            self.target_pub.put(TargetChange(state.tick, point, True, "", wanted.source).encode())
        return state

    def regroup(self, state: WorldState) -> WorldState:
        """Apply the joins and leaves due at the start of this tick: the scenario's (once), then
        the requests that came since the last tick, in order, each judged by
        `tether.model.group`; publish the decision on each (applied from this tick, or refused
        and why) and grow the run's keys for the newcomers."""
        decided: list[Decision] = []
        if state.tick in self.scenario.request_ticks and state.tick > self.scheduled_done:
            joins, leaves, split = self.scenario.requests(state.tick)
            self.setup, state, decided = regroup(self.setup, state, joins, leaves, split, "scenario")
        self.scheduled_done = max(self.scheduled_done, state.tick)
        for sample in bus.drain(self.requests):
            parsed = keys.parse(str(sample.key_expr))
            source = parsed.name if parsed is not None else ""
            try:
                wanted = GroupRequest.decode(sample.payload.to_bytes())
            except WireError as exc:
                self.rejections.add(WireError(exc.reason, exc.detail, str(sample.key_expr)))
                decided.append(Decision(state.tick, "request", False, -1, None, Refusal.MALFORMED, exc.detail, source))
                continue
            source = wanted.source or source
            if wanted.kind == JOIN:
                self.setup, state, more = regroup(self.setup, state, [wanted.position], (), False, source)
            else:
                self.setup, state, more = regroup(self.setup, state, (), [wanted.robot], wanted.split, source)
            decided += more
        if not decided:
            return state
        self.grow(state)
        members = int(present(state).sum())
        for d in decided:
            text = "applied" if d.applied else f"refused ({d.reason}: {d.detail})"
            (log.info if d.applied else log.warning)(
                "%s of robot %d from %s at tick %d %s", d.kind, d.robot, d.source, d.tick, text
            )
            position = np.zeros(0) if d.position is None else np.asarray(d.position, dtype=float)
            kind = d.kind if d.kind in ("join", "leave") else "join"
            change = GroupChange(
                d.tick, kind, d.applied, d.robot, position, d.reason, d.detail, d.source, len(state.positions), members
            )
            self.group_pub.put(change.encode())
        self.decisions += decided
        self.await_claims([d.robot for d in decided if d.applied and d.kind == "join"])
        return state

    def await_claims(self, newcomers: list[int]) -> None:
        """Until every newcomer has a live controller, or `join_wait` s: an agent that steers
        every robot, adopts or takes newcomers claims it on the world's decision, and steers it
        from this very tick, as `tether sim` moves it (a newcomer no one claims holds still)."""
        idle, until = bus.Idle(high=5e-3), time.monotonic() + self.timing.join_wait
        while any(self.claims.owner(r) is None for r in newcomers) and time.monotonic() < until:
            idle.busy() if self.service() else idle.wait()

    def grow(self, state: WorldState) -> None:
        """Routes, publishers and claims for the robots that joined; the info says who is in the group."""
        n, total = self.scenario.robots, len(state.positions)
        for i in range(len(self.rids), total):
            rid = keys.rid(i, n)  # the run's naming stays the first robots' ('r012' for robot 12 of 32)
            self.rids.append(rid)
            self.routes[keys.command(self.run, rid)] = i
            self.readings.append(bus.publisher(self.session, keys.reading(self.run, rid)))
        self.claims.robots = total
        departed = tuple(np.flatnonzero(~present(state)).tolist())
        self.info = replace(self.info, total=total, departed=departed)

    def publish(self, state: WorldState, held: np.ndarray) -> None:
        self.state_pub.put(
            State(
                state.tick,
                state.positions,
                self.setup.leader if self.setup.leader is not None else -1,
                held,
                self.held_steps,
                self.rejections.total,
                state.target,
                state.heading,
                state.present,
            ).encode()
        )

    def step(self, state: WorldState) -> tuple[WorldState, np.ndarray]:
        with self.stages.stage("sensing"):
            sensed = observation(self.setup, state)
        with self.stages.stage("encoding"):
            payloads = encode_readings(state.tick, sensed.readings)
        with self.stages.stage("publishing"):
            if state.present is None:
                for pub, payload in zip(self.readings, payloads):
                    pub.put(payload)
            else:  # a robot that left gets no reading
                for pub, payload, here in zip(self.readings, payloads, state.present):
                    if here:
                        pub.put(payload)
        with self.stages.stage("waiting"):
            collector = self.collect(state.tick, state.present)
        held = collector.held()
        self.held_steps += len(held)
        with self.stages.stage("applying"):
            return transition(self.setup, state, collector.steps), held


def served_by(session: zenoh.Session, run: str, timeout: float = OWNER_WAIT) -> set[str]:
    """The worlds (zenoh ids) that answer the run's info query within `timeout` seconds."""
    return {info.world for info in bus.infos(session, run, timeout)}


def main(
    conf: zenoh.Config,
    scenario,
    run: str,
    ticks: int | None = None,
    seed: int | None = None,
    timing: Timing = Timing(),
    on_progress: Callable[[int, int, float], None] | None = None,
    resume: Resume | None = None,
) -> Status:
    """Serve one run to its end, from tick 0 or from `resume`; returns the final status (phase
    'done'). Raises Incomplete for a run that was aborted, RunError if another world serves `run`."""
    keys.check_name(run)
    warm(Role.WORLD, (scenario.dim,))  # the run's kernels, before the first tick's deadline
    ticks = scenario.ticks if ticks is None else ticks
    with bus.Held() as kept, bus.open_session(conf) as session:  # (closed first: see bus.Held)
        others = served_by(session, run)
        if others:
            raise RunError(f"run {run!r} is already served by world {min(others)}: choose another --run name")
        resumed = {} if resume is None else {"tick": resume.state.tick, "log": resume.log}
        seed = seed if seed is not None else scenario.seed
        world = World(session, scenario, run, ticks, seed, timing, kept, resumed)
        world.check_owner()
        if resume is None:
            state, held = initial(scenario, world.setup), np.zeros(0, dtype=np.int64)
        else:
            state, held, world.held_steps = resume.state, resume.held, resume.held_steps
            world.scheduled_done = state.tick  # the log's state of that tick has its joins and leaves
            world.setup = fit(world.setup, len(state.positions))
            world.grow(state)
            log.info("run %s resumes at tick %d of %d from %s", run, state.tick, ticks, resume.log)
        first = state.tick
        bus.settle()
        started = time.perf_counter()
        try:
            world.wait_for_start(first, int(present(state).sum()))
            world.status("running", first)
            if on_progress is not None:  # tick `first` begins: the end of start-up
                on_progress(first, ticks, 0.0)
            world.stages.begin()
            started, shown, begun = time.perf_counter(), 0.0, -math.inf
            while True:
                if timing.rate:  # a paced run: a tick starts no sooner than 1 / rate s after the one before
                    time.sleep(max(0.0, begun + 1.0 / timing.rate - time.perf_counter()))
                    begun = time.perf_counter()
                with world.stages.stage("regroup"):  # joins and leaves: judging, keys, newcomers' claims
                    state = world.regroup(state)
                state = world.retarget(state)
                with world.stages.stage("publishing"):
                    world.publish(state, held)
                if state.tick >= ticks:
                    break
                with world.stages.stage("monitors"):
                    world.keep_up(state.tick)
                state, held = world.step(state)
                if on_progress is not None and time.perf_counter() - shown > 0.5:
                    shown = time.perf_counter()
                    on_progress(state.tick, ticks, (state.tick - first) / max(shown - started, 1e-9))
            final = world.status("done", state.tick, seconds=time.perf_counter() - started)
        except KeyboardInterrupt:
            final = world.status("aborted", state.tick, "interrupted", time.perf_counter() - started)
        except Exception as exc:
            world.status("aborted", state.tick, f"world failed: {exc}", time.perf_counter() - started)
            raise RunError(f"world failed at tick {state.tick}: {exc}") from exc
        finally:
            world.wait_for_monitors()
            time.sleep(timing.linger)
            world.commands.close()
        if on_progress is not None:
            on_progress(state.tick, ticks, (final.tick - first) / max(final.seconds, 1e-9))
        if final.phase != "done":
            raise Incomplete(
                f"run {run} {final.phase} at tick {final.tick} of {ticks}: {final.reason}", {"status": final}
            )
        return final
