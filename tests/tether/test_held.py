"""No declaration outlives the `bus.Held` it was made under, the world's and an agent's, even
when construction fails half-way: on a real zenoh session (loopback, no scouting), with a session
that refuses its k-th declaration (fault injection; each declaration it lets through is real)."""

import time

import pytest
import zenoh

from tether import bus
from tether.agents.node import Bus
from tether.launch import free_port
from tether.scenario import resolve
from tether.wire import keys
from tether.world.node import Timing, World

pytestmark = pytest.mark.network
RUN = "held"


class Refused(Exception):
    """The injected failure: a declaration the session refuses."""


class Refusing:
    """A real session that makes the declarations asked of it and remembers them, but refuses the
    one after the first `allowed` (None: refuses none)."""

    ENTITIES = ("declare_publisher", "declare_subscriber", "declare_queryable", "declare_token")

    def __init__(self, session: zenoh.Session, allowed: int | None = None):
        self.session, self.allowed = session, allowed
        self.made: list = []  # subscribers, publishers, queryables, tokens
        self.keys: list = []  # declared key expressions
        self.undeclared: list = []  # key expressions undeclared

    def declaring(self, into: list, declare):
        def made(*args, **kwargs):
            if self.allowed is not None and self.count() >= self.allowed:
                raise Refused(f"declaration {self.allowed + 1} refused")
            into.append(declare(*args, **kwargs))
            return into[-1]

        return made

    def wrapped(self, source, name: str):
        found = getattr(source, name)
        if name in self.ENTITIES:
            return self.declaring(self.made, found)
        return self.declaring(self.keys, found) if name == "declare_keyexpr" else found

    def __getattr__(self, name):
        return self.wrapped(self.session, name)

    def liveliness(self):
        outer, liveliness = self, self.session.liveliness()

        class Liveliness:
            def __getattr__(self, name):
                return outer.wrapped(liveliness, name)

        return Liveliness()

    def undeclare(self, key) -> None:
        self.undeclared.append(key)
        self.session.undeclare(key)

    def count(self) -> int:
        return len(self.made) + len(self.keys)

    def leaked(self) -> list[str]:
        """What it declared that is still declared: zenoh refuses to undeclare an entity twice."""
        left = []
        for entity in self.made:
            try:
                name = f"{type(entity).__name__} {getattr(entity, 'key_expr', '')}"
                entity.undeclare()
            except zenoh.ZError:
                continue
            left.append(name)
        undeclared = {id(k) for k in self.undeclared}
        return left + [f"KeyExpr {k}" for k in self.keys if id(k) not in undeclared]


@pytest.fixture(scope="module")
def endpoint():
    return f"tcp/127.0.0.1:{free_port()}"


@pytest.fixture(scope="module")
def session(endpoint):
    with bus.open_session(bus.config("peer", [endpoint])) as s:
        yield s


def world(session, held: bus.Held) -> World:
    scenario = resolve("deadlock")
    return World(session, scenario, RUN, 10, scenario.seed, Timing(), held)


def declarations(make) -> int:
    """How many declarations `make(session, held)` makes when none is refused (all undeclared after)."""
    with bus.open_session(bus.config("peer", ["tcp/127.0.0.1:0"])) as session:
        counting = Refusing(session)
        with bus.Held() as held:
            make(counting, held)
        assert counting.count() > 0 and counting.leaked() == []
        return counting.count()


def agent(session, held: bus.Held) -> Bus:
    made = Bus(session, RUN, 600, "a1", held=held)  # three key groups: 0-255, 256-511, 512-599
    made.claim(list(range(10, 600)))
    made.announce()
    return made


@pytest.mark.parametrize("make", [world, agent], ids=["world", "agent"])
def test_a_construction_refused_at_any_declaration_leaves_none_declared(session, make):
    total = declarations(make)
    for allowed in range(total) if make is world else sorted({0, 1, 2, 3, 300, total - 4, total - 2, total - 1}):
        refusing = Refusing(session, allowed)
        with pytest.raises(Refused), bus.Held() as held:
            make(refusing, held)
        assert refusing.count() == allowed  # it got that far, then failed
        assert refusing.leaked() == [], f"declarations left after a failure at declaration {allowed + 1} of {total}"


def test_another_session_sees_the_world_s_declarations_until_its_held_is_released(session, endpoint):
    """The same, seen from another process's side of the bus: a publisher that matches the world's
    commands subscriber, a querier that matches its info queryable, a liveliness query for its token."""
    with bus.open_session(bus.config("peer", ["tcp/127.0.0.1:0"], [endpoint])) as other:
        commands = other.declare_publisher(keys.agent_commands(RUN, "a1"))
        info = other.declare_querier(keys.info(RUN))

        def seen() -> tuple[bool, bool, bool]:
            token = bool(bus.replies(other.liveliness().get(keys.world_alive(RUN)), 1.0))
            return commands.matching_status.matching, info.matching_status.matching, token

        def until(wanted: tuple[bool, bool, bool]) -> tuple[bool, bool, bool]:
            deadline, now = time.monotonic() + 10, seen()
            while now != wanted and time.monotonic() < deadline:
                time.sleep(0.05)
                now = seen()
            return now

        assert until((False, False, False)) == (False, False, False)
        with bus.Held() as held:
            made = world(session, held)
            assert until((True, True, True)) == (True, True, True)
        assert until((False, False, False)) == (False, False, False)  # (the world itself still alive)
        del made
        commands.undeclare()
        info.undeclare()
