"""Zenoh session set-up and the few publishing/receiving conventions every process follows:
declared publishers with CongestionControl.BLOCK and express=False (never lose a message
silently), FIFO channel handlers or an `Inbox` drained by the process's own loop, and every
declaration held (`Held`) so that none outlives the process's use of its session."""

from __future__ import annotations

import json
import logging
import os
import re
import signal
import threading
import time
from collections import deque
from collections.abc import Iterable, Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path
from typing import Protocol, TypeVar

import zenoh

from tether import probe
from tether.errors import ConfigError, RunError, WireError
from tether.wire import RunInfo, keys

log = logging.getLogger("tether.bus")
FIFO_CAPACITY = 1 << 16
MODES = ("peer", "client", "router")


def config(
    mode: str | None = None,
    listen: Iterable[str] = (),
    connect: Iterable[str] = (),
    file: str | Path | None = None,
    multicast: bool = False,
) -> zenoh.Config:
    """A zenoh config: from `file` (json5) if given, else defaults; explicit endpoints and mode
    override it (no mode: the file's, or peer). Multicast scouting stays off unless asked for, so
    runs are hermetic."""
    if mode is None and not file:
        mode = "peer"
    if mode is not None and mode not in MODES:
        raise ConfigError(f"zenoh mode must be one of {', '.join(MODES)}, got {mode!r}")
    if file and not Path(file).is_file():
        raise ConfigError(f"zenoh configuration {file}: no such file")
    try:
        conf = zenoh.Config.from_file(str(file)) if file else zenoh.Config()
        if mode is not None:
            conf.insert_json5("mode", json.dumps(mode))
        if not file or not multicast:
            conf.insert_json5("scouting/multicast/enabled", json.dumps(multicast))
        listen, connect = list(listen), list(connect)
        if listen:
            conf.insert_json5("listen/endpoints", json.dumps(listen))
        if connect:
            conf.insert_json5("connect/endpoints", json.dumps(connect))
    except zenoh.ZError as exc:
        raise ConfigError(f"bad zenoh configuration: {exc}") from None
    return conf


@contextmanager
def open_session(conf: zenoh.Config) -> Iterator[zenoh.Session]:
    """The session, closed on the way out. Zenoh bounds a close in time; a session holding tens of
    thousands of declarations can take longer, which is logged, not raised: the process is
    leaving, and the OS closes its sockets anyway."""
    try:
        session = zenoh.open(conf)
    except zenoh.ZError as exc:
        raise ConfigError(refusal(conf, exc)) from None
    try:
        yield session
    finally:
        try:
            session.close()
        except zenoh.ZError as exc:
            log.warning("closing the zenoh session: %s", exc)


class Declaration(Protocol):
    def undeclare(self) -> None: ...


Declared = TypeVar("Declared", bound=Declaration)


def undeclare(entity: Declaration) -> None:
    """Undeclare a zenoh declaration unless it was already (zenoh says so with an error), or its
    session is closed."""
    try:
        entity.undeclare()
    except zenoh.ZError:
        pass


@contextmanager
def declared(entity: Declared) -> Iterator[Declared]:
    """A zenoh declaration (subscriber, publisher, liveliness token, queryable) undeclared on the
    way out, unless it was already (`ExitStack.enter_context(declared(...))`: no exception leaves
    one behind, and the loop may still undeclare it early, e.g. a token to say it is leaving)."""
    try:
        yield entity
    finally:
        undeclare(entity)


Many = TypeVar("Many", list, dict)


class Held(ExitStack):
    """What a process holds on its session, released in reverse on the way out, an error's way
    too: its declarations (`keep`, `keep_all`, `keep_keys`), pumps (`contextlib.closing`) and any
    other callback. A process's main enters it before its session, so the session closes first:
    closing releases every declaration at once, where undeclaring one by one costs zenoh time
    quadratic in their number (1.5 s for 10,000 publishers), and the releases after it are no-ops.
    A session that outlives the stack (a library's, a test's) gets each one undeclared."""

    def keep(self, entity: Declared) -> Declared:
        return self.enter_context(declared(entity))

    def keep_all(self, entities: Many) -> Many:
        """A list of declarations (or a dict of them, its values), each undeclared on the way out,
        the last first, those added after this call too: hand it over empty, then fill it, and an
        error half-way through leaves none behind."""

        def release() -> None:
            for entity in reversed(list(_flat(entities))):
                undeclare(entity)

        self.callback(release)
        return entities

    def keep_keys(self, session: zenoh.Session, declared: Many) -> Many:
        """Declared key expressions (`declare_keys`'s list, or a dict of such lists), undeclared
        on the way out as `keep_all`'s declarations are."""

        def release() -> None:
            for key in reversed(list(_flat(declared))):
                try:
                    session.undeclare(key)
                except zenoh.ZError:  # its session is closed
                    pass

        self.callback(release)
        return declared


def _flat(many: list | dict) -> Iterator:
    """The items of a list, or of a dict's values, a value that is a list counting as its items."""
    for item in many.values() if isinstance(many, dict) else many:
        if isinstance(item, list):
            yield from item
        else:
            yield item


def endpoints(conf: zenoh.Config, which: str) -> list[str]:
    """The `which` ("listen" or "connect") endpoints of a configuration."""
    try:
        found = json.loads(conf.get_json(f"{which}/endpoints"))
    except (zenoh.ZError, ValueError):
        return []
    if isinstance(found, dict):  # (per mode: {"router": [...], "peer": [...]})
        found = [e for v in found.values() for e in (v if isinstance(v, list) else [v])]
    return [str(e) for e in found] if isinstance(found, list) else [str(found)]


def refusal(conf: zenoh.Config, exc: Exception) -> str:
    """One line for a session that did not open: each endpoint and why, in tether's words where
    zenoh's log says why (`tether.probe`), never a Rust source path or a credential."""
    text = probe.clean(str(exc))
    if "Unable to connect" not in text:
        return f"cannot open zenoh session: {text[:300]}"
    found = probe.diagnose(str(conf))
    if not found:
        named = re.findall(r"Single\(([^)]+)\)", text) or endpoints(conf, "connect")
        return f"cannot connect to {', '.join(named) or 'any endpoint'}: refused (RUST_LOG=warn shows zenoh's reason)"
    return "cannot connect to " + "; ".join(f"{endpoint}: {why}" for endpoint, why in found.items())


QUIET = "zenoh::api::session=info"
"""The zenoh log directive tether appends to RUST_LOG: at debug, zenoh's session logs its whole
configuration, the user's password with it; at info and above nothing of it."""


def zenoh_log() -> None:
    """Start zenoh's own log (on stdout) when RUST_LOG asks for it, with `QUIET` last, which wins
    over any earlier directive for that target: no level of RUST_LOG prints a credential."""
    if os.environ.get("RUST_LOG"):
        os.environ["RUST_LOG"] = f"{os.environ['RUST_LOG']},{QUIET}"
        zenoh.init_log_from_env_or("error")


def dictionary(conf: zenoh.Config) -> None:
    """Check the router's user/password dictionary (`transport/auth/usrpwd/dictionary_file`), if it
    has one, as zenoh reads it, so that a bad line is named by its number (zenoh says only `invalid
    format`); the line itself is never shown, as it may hold a password."""
    try:
        path = json.loads(conf.get_json("transport/auth/usrpwd/dictionary_file"))
    except (zenoh.ZError, ValueError):
        return
    if not path:
        return
    try:
        lines = Path(path).read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"credentials dictionary {path}: cannot be read ({type(exc).__name__})") from None
    for n, line in enumerate(lines, 1):
        if not line.strip():
            continue
        user, colon, password = line.partition(":")
        problem = (
            "no ':'" if not colon else "an empty user" if not user else "an empty password" if not password else ""
        )
        if problem:
            raise ConfigError(f"credentials dictionary {path}, line {n}: not user:password ({problem}; line not shown)")


def publisher(session: zenoh.Session, key: str, local: bool = True) -> zenoh.Publisher:
    """A publisher that blocks rather than drops; without `local`, its puts reach other sessions only."""
    return session.declare_publisher(
        key,
        congestion_control=zenoh.CongestionControl.BLOCK,
        express=False,
        allowed_destination=None if local else zenoh.Locality.REMOTE,
    )


def declare_keys(session: zenoh.Session, names, into: list | None = None) -> list:
    """Declare concrete key expressions a wildcard subscriber will receive on, so zenoh resolves
    each route once; appended to `into` (a list `Held.keep_keys` holds) one by one, and returned.
    Keep the list alive for the session's life: a dropped KeyExpr is undeclared, and routes fall
    back to a per-message resolution whose cost grows with N."""
    into = [] if into is None else into
    into.extend(session.declare_keyexpr(name) for name in names)
    return into


def subscriber(
    session: zenoh.Session, key: str, capacity: int = FIFO_CAPACITY
) -> zenoh.Subscriber[zenoh.handlers.Handler[zenoh.Sample]]:
    return session.declare_subscriber(key, zenoh.handlers.FifoChannel(capacity))


def drain(handler, limit: int = 1 << 30) -> list:
    """Everything waiting in a FIFO handler, without blocking."""
    items: list = []
    while len(items) < limit:
        item = handler.try_recv()
        if item is None:
            break
        items.append(item)
    return items


class _Handoff:
    """Samples on their way from zenoh's threads to the process's loop, at most `capacity` of them:
    `take(timeout, until)` (see Pump and Inbox)."""

    def __init__(self, capacity: int):
        self.capacity = capacity
        self.items: deque = deque()
        self.ready = threading.Condition()
        self.closed = False
        self.awaited: str | None = None  # the key `take(until=...)` waits for
        self.found = False  # whether a sample on `awaited` came in

    def _arrived(self, burst) -> None:
        """Called with `ready` held, once `burst` is in `items`: wake the loop if it waits for it."""
        awaited = self.awaited
        if awaited is None or len(self.items) >= self.capacity:
            self.ready.notify_all()
        elif any(str(sample.key_expr) == awaited for sample in burst):
            self.found = True
            self.ready.notify_all()

    def take(self, timeout: float = 0.0, limit: int = 1 << 30, until: str | None = None) -> list:
        """The samples so far (at most `limit`), waiting up to `timeout` s for the first or, with
        `until`, for a sample on that key (the loop then sleeps through the others' arrival, and
        is woken once, by the one it waits for, or when the handoff is full)."""
        with self.ready:
            if until is not None and timeout > 0 and not self.closed:
                self.found = any(str(sample.key_expr) == until for sample in self.items)
                self.awaited = until
                end = time.monotonic() + timeout
                while not self.found and not self.closed and len(self.items) < self.capacity:
                    left = end - time.monotonic()
                    if left <= 0:
                        break
                    self.ready.wait(left)
                self.awaited, self.found = None, False
            elif not self.items and timeout > 0 and not self.closed:
                self.ready.wait(timeout)
            items = self.items
            out = [items.popleft() for _ in range(min(limit, len(items)))]
            if out:
                self.ready.notify_all()
        return out


class Inbox(_Handoff):
    """Subscribers whose samples zenoh hands, in its own threads, to a callback that queues them
    for the loop: `take(timeout, until)` as a Pump's, with one thread fewer between a sample and
    the loop (no pump thread to wake first). At most `capacity` samples wait; beyond that the
    callback waits for the loop, which holds zenoh's receiving thread and so the publishers back
    (BLOCK congestion control), as a full FIFO channel does. `close()` (or `drop`) a subscriber
    before its session closes."""

    def __init__(self, capacity: int = FIFO_CAPACITY):
        super().__init__(capacity)
        self.subscribers: dict[str, zenoh.Subscriber[None]] = {}

    def _on(self, sample) -> None:
        with self.ready:
            while len(self.items) >= self.capacity and not self.closed:
                self.ready.wait(0.1)
            self.items.append(sample)
            self._arrived((sample,))

    def subscribe(self, session: zenoh.Session, key: str) -> None:
        """Take in the samples of `key` (a key expression) too."""
        self.subscribers[key] = session.declare_subscriber(key, self._on)

    def drop(self, key: str) -> None:
        """Take in `key`'s samples no more (those already in stay)."""
        sub = self.subscribers.pop(key, None)
        if sub is not None:
            try:
                sub.undeclare()
            except zenoh.ZError:  # its session is gone
                pass

    def close(self) -> None:
        with self.ready:
            self.closed = True
            self.ready.notify_all()
        for key in list(self.subscribers):
            self.drop(key)


class Pump(_Handoff):
    """Threads that wait on FIFO subscribers, each blocked in its channel's `recv` (no polling), and move
    what arrives to the process's loop in bursts: `take(timeout)` returns the samples so far (of
    every subscriber, in the order they came), waiting up to `timeout` s for the first, so a loop
    with nothing to do sleeps in the kernel.
    At most `capacity` samples wait here; beyond that the pump stops draining the subscriber,
    whose FIFO then fills and holds the publishers back (BLOCK congestion control), as before.
    `close()` it before its session closes: a thread still blocked in zenoh when the interpreter
    exits is torn down inside native code, which aborts the process."""

    def __init__(
        self,
        subscriber: zenoh.Subscriber,
        *others: zenoh.Subscriber,
        capacity: int = FIFO_CAPACITY,
        name: str = "tether-pump",
    ):
        # the pump blocks on the subscriber's channel, not on the subscriber itself, which stays
        # free to be undeclared from the loop (the channel then ends, and so does the pump)
        super().__init__(capacity)
        self.subscribers = [subscriber, *others]
        self.subscriber = subscriber
        self.running = len(self.subscribers)
        self.threads = [
            threading.Thread(target=self._run, args=(sub.handler,), name=name, daemon=True) for sub in self.subscribers
        ]
        for thread in self.threads:
            thread.start()

    def _run(self, channel) -> None:
        while True:
            try:
                burst = [channel.recv()]
            except Exception:  # the subscriber or its session closed
                with self.ready:
                    self.running -= 1
                    self.closed = self.closed or not self.running
                    self.ready.notify_all()
                return
            burst += drain(channel, self.capacity)
            with self.ready:
                while len(self.items) >= self.capacity and not self.closed:
                    self.ready.wait(0.1)
                self.items.extend(burst)
                self._arrived(burst)

    def close(self, timeout: float = 5.0) -> None:
        """Undeclare the subscribers, which ends the channels and so the threads; wait for them."""
        with self.ready:
            self.closed = True
            self.ready.notify_all()
        for sub in self.subscribers:
            try:
                sub.undeclare()
            except Exception:  # already undeclared, or its session is gone
                pass
        for thread in self.threads:
            thread.join(timeout)


class Idle:
    """Back-off for a polling loop: sleeps from 50 µs up to 1 ms while nothing arrives."""

    def __init__(self, low: float = 50e-6, high: float = 2e-4):
        self.low, self.high, self.delay = low, high, low

    def busy(self) -> None:
        self.delay = self.low

    def wait(self) -> None:
        time.sleep(self.delay)
        self.delay = min(self.high, self.delay * 2)


def settle() -> None:
    """Call once a process has declared everything: move what exists to the permanent generation
    and make young collections rarer, so the garbage collector stops rescanning thousands of
    long-lived zenoh handles on the hot path."""
    import gc

    gc.collect()
    gc.freeze()
    gc.set_threshold(50_000, 50, 100)


def stop_on_signals() -> None:
    """Turn SIGTERM and SIGHUP (a closed terminal signals its whole process group) into
    KeyboardInterrupt, so every process loop shuts down the same clean way as on SIGINT (which is
    given Python's own handler back: the command's early one would exit at once)."""

    def handler(signum, frame):
        raise KeyboardInterrupt

    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, handler)
    signal.signal(signal.SIGHUP, handler)


def replies(handler, timeout: float) -> list:
    """The replies of a get until its stream ends, or `timeout` seconds at most (iterating the
    handler instead waits for the end of the stream, however long that takes)."""
    out, until = [], time.monotonic() + timeout
    while time.monotonic() < until:
        try:
            reply = handler.try_recv()
        except zenoh.ZError:  # empty and closed: every reply is in
            break
        if reply is None:
            time.sleep(2e-3)
        else:
            out.append(reply)
    return out


def ask(session: zenoh.Session, run: str, timeout: float):
    """The run's info query, every answer kept (zenoh's default consolidation keeps one per key:
    a second world, or a forged answer, would hide the others)."""
    return session.get(keys.info(run), timeout=timeout, consolidation=zenoh.ConsolidationMode.NONE)


def infos(session: zenoh.Session, run: str, timeout: float = 1.0) -> list[RunInfo]:
    """Every answer to the run's info query within `timeout` seconds: one per world serving it."""
    found = []
    for reply in replies(ask(session, run, timeout), timeout + 0.5):
        if reply.ok is not None:
            try:
                found.append(RunInfo.decode(reply.ok.payload.to_bytes()))
            except WireError as exc:
                log.warning("an answer on %s was rejected: %s", keys.info(run), exc)
    return found


def fetch_info(session: zenoh.Session, run: str, timeout: float) -> RunInfo:
    """Ask the world for the run's parameters, retrying until it answers or `timeout` passes."""
    until = time.monotonic() + timeout
    while time.monotonic() < until:
        for reply in replies(ask(session, run, 1.0), 2.0):
            if reply.ok is not None:
                try:
                    return RunInfo.decode(reply.ok.payload.to_bytes())
                except WireError as exc:  # (anyone can answer: a forged answer is no reason to stop)
                    log.warning("an answer on %s was rejected: %s", keys.info(run), exc)
        time.sleep(0.1)
    raise RunError(f"no world answered on {keys.info(run)} within {timeout:g} s")


class Watch:
    """Presence of one liveliness token (e.g. the world's): `lost()` is true once the token has
    been seen and then gone for longer than `patience` seconds, or never seen for that long
    after `first` seconds. `returns` counts the times it came back after it had gone (a partition
    that healed, say)."""

    def __init__(self, session: zenoh.Session, key: str, patience: float, first: float):
        self.sub = session.liveliness().declare_subscriber(key, zenoh.handlers.FifoChannel(64), history=True)
        self.patience, self.alive, self.seen, self.returns = patience, False, False, 0
        self.since = time.monotonic() + first - patience

    def lost(self) -> bool:
        for sample in drain(self.sub):
            alive = sample.kind == zenoh.SampleKind.PUT
            self.returns += alive and self.seen and not self.alive
            self.alive, self.seen = alive, self.seen or alive
            self.since = time.monotonic()
        return not self.alive and time.monotonic() - self.since > self.patience
