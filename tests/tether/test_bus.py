"""bus.Pump on a real zenoh session (loopback, no scouting): order, waiting, back-pressure, close."""

import threading
import time

import pytest

from tether import bus

pytestmark = pytest.mark.network


@pytest.fixture()
def session():
    with bus.open_session(bus.config("peer", ["tcp/127.0.0.1:0"])) as s:
        yield s


@pytest.fixture()
def pumped(session):
    """Makes pumps, and closes them before the session closes, as the nodes do."""
    made = []

    def make(*args, **kwargs):
        made.append(bus.Pump(*args, **kwargs))
        return made[-1]

    yield make
    for pump in made:
        pump.close()


def _routed(pub, timeout: float = 5.0) -> bool:
    """Whether a subscriber matches `pub` within `timeout` seconds (its route is in place)."""
    until = time.monotonic() + timeout
    while not pub.matching_status.matching and time.monotonic() < until:
        time.sleep(1e-3)
    return pub.matching_status.matching


def test_a_pump_hands_over_every_sample_in_order(session, pumped):
    pump = pumped(bus.subscriber(session, "test/pump/order"))
    pub = bus.publisher(session, "test/pump/order")
    for i in range(500):
        pub.put(str(i).encode())
    got, until = [], time.monotonic() + 10
    while len(got) < 500 and time.monotonic() < until:
        got += [int(s.payload.to_bytes()) for s in pump.take(timeout=0.1)]
    assert got == list(range(500))


def test_a_pump_of_two_subscribers_hands_over_both(session, pumped):
    pump = pumped(bus.subscriber(session, "test/pump/one"), bus.subscriber(session, "test/pump/two"))
    one, two = bus.publisher(session, "test/pump/one"), bus.publisher(session, "test/pump/two")
    for i in range(100):
        (one if i % 2 else two).put(str(i).encode())
    got, until = [], time.monotonic() + 10
    while len(got) < 100 and time.monotonic() < until:
        got += [int(s.payload.to_bytes()) for s in pump.take(timeout=0.1)]
    assert sorted(got) == list(range(100))
    assert [g for g in got if g % 2] == list(range(1, 100, 2))  # each subscriber's in order


def test_take_waits_for_the_first_sample_and_no_longer(session, pumped):
    pump = pumped(bus.subscriber(session, "test/pump/wait"))
    started = time.monotonic()
    assert pump.take(timeout=0.2) == []
    assert 0.15 < time.monotonic() - started < 2.0
    pub = bus.publisher(session, "test/pump/wait")
    threading.Timer(0.1, lambda: pub.put(b"late")).start()
    started = time.monotonic()
    got = pump.take(timeout=5.0)
    assert [s.payload.to_bytes() for s in got] == [b"late"] and time.monotonic() - started < 4.0


def test_take_until_a_key_sleeps_through_the_others_and_wakes_on_it(session, pumped):
    pump = pumped(bus.subscriber(session, "test/pump/until/*"))
    pubs = {name: bus.publisher(session, f"test/pump/until/{name}") for name in ("a", "b", "last")}
    started = time.monotonic()
    pubs["a"].put(b"1")
    assert [s.payload.to_bytes() for s in pump.take(timeout=0.3, until="test/pump/until/last")] == [b"1"]
    assert time.monotonic() - started > 0.25  # the first sample did not end the wait: it waited it out

    def send():
        pubs["a"].put(b"2")
        time.sleep(0.1)
        pubs["b"].put(b"3")
        time.sleep(0.1)
        pubs["last"].put(b"4")

    threading.Thread(target=send, daemon=True).start()
    got = pump.take(timeout=5.0, until="test/pump/until/last")
    assert [s.payload.to_bytes() for s in got] == [b"2", b"3", b"4"]
    pubs["last"].put(b"5")
    time.sleep(0.2)
    started = time.monotonic()  # already in: no wait
    assert [s.payload.to_bytes() for s in pump.take(timeout=5.0, until="test/pump/until/last")] == [b"5"]
    assert time.monotonic() - started < 1.0


def test_a_full_pump_stops_draining_and_loses_nothing(session, pumped):
    pump = pumped(bus.subscriber(session, "test/pump/full", capacity=8), capacity=4)
    pub = bus.publisher(session, "test/pump/full")
    sent = 200
    threading.Thread(target=lambda: [pub.put(str(i).encode()) for i in range(sent)], daemon=True).start()
    time.sleep(0.5)
    assert len(pump.items) <= 4 + 8 + 1  # held back: its own capacity, plus at most a burst of the FIFO's
    got, until = [], time.monotonic() + 10
    while len(got) < sent and time.monotonic() < until:
        got += [int(s.payload.to_bytes()) for s in pump.take(timeout=0.1, limit=3)]
    assert got == list(range(sent))


def test_closing_a_pump_ends_its_thread(session):
    pump = bus.Pump(bus.subscriber(session, "test/pump/closing"))
    started = time.monotonic()
    pump.close()
    assert not any(t.is_alive() for t in pump.threads) and pump.closed and time.monotonic() - started < 4.0
    assert pump.take(timeout=0.5) == []


def test_a_pump_closes_with_its_subscriber(session):
    sub = bus.subscriber(session, "test/pump/close")
    pump = bus.Pump(sub)
    sub.undeclare()
    until = time.monotonic() + 5
    while not pump.closed and time.monotonic() < until:
        time.sleep(0.01)
    assert pump.closed and pump.take(timeout=1.0) == []


def test_an_inbox_hands_over_every_sample_in_order_and_wakes_on_the_awaited_key(session):
    inbox = bus.Inbox()
    try:
        inbox.subscribe(session, "test/inbox/*")
        pubs = {name: bus.publisher(session, f"test/inbox/{name}") for name in ("a", "last")}
        assert all(_routed(pub) for pub in pubs.values())
        for i in range(300):
            pubs["a"].put(str(i).encode())
        got, until = [], time.monotonic() + 10
        while len(got) < 300 and time.monotonic() < until:
            got += [int(s.payload.to_bytes()) for s in inbox.take(timeout=0.1)]
        assert got == list(range(300))
        threading.Timer(0.2, lambda: (pubs["a"].put(b"x"), pubs["last"].put(b"y"))).start()
        started = time.monotonic()
        assert [s.payload.to_bytes() for s in inbox.take(timeout=5.0, until="test/inbox/last")] == [b"x", b"y"]
        assert 0.15 < time.monotonic() - started < 4.0
        inbox.drop("test/inbox/*")
        pubs["a"].put(b"gone")
        assert inbox.take(timeout=0.3) == []
    finally:
        inbox.close()
    assert inbox.closed and not inbox.subscribers


def test_a_full_inbox_holds_zenoh_back_and_loses_nothing(session):
    inbox = bus.Inbox(capacity=4)
    try:
        inbox.subscribe(session, "test/inbox/full")
        pub = bus.publisher(session, "test/inbox/full")
        assert _routed(pub)
        threading.Thread(target=lambda: [pub.put(str(i).encode()) for i in range(100)], daemon=True).start()
        time.sleep(0.5)
        assert len(inbox.items) <= 4
        got, until = [], time.monotonic() + 10
        while len(got) < 100 and time.monotonic() < until:
            got += [int(s.payload.to_bytes()) for s in inbox.take(timeout=0.1, limit=3)]
        assert got == list(range(100))
    finally:
        inbox.close()


def test_replies_end_with_their_stream_or_at_the_deadline(session):
    queryable = session.declare_queryable("test/replies/here")
    started = time.monotonic()
    assert bus.replies(session.get("test/replies/nobody", timeout=0.2), 5.0) == []
    assert time.monotonic() - started < 4.0  # the stream ended before the deadline

    def answer():
        query = queryable.recv()
        query.reply("test/replies/here", b"yes")
        query.drop()

    threading.Thread(target=answer, daemon=True).start()
    got = bus.replies(session.get("test/replies/here", timeout=2.0), 5.0)
    assert [r.ok.payload.to_bytes() for r in got] == [b"yes"]
    started = time.monotonic()
    bus.replies(session.get("test/replies/here", timeout=30.0), 0.3)  # nobody answers: the deadline ends it
    assert time.monotonic() - started < 2.0


def test_held_releases_every_declaration_on_an_error_s_way_out(session):
    """bus.Held: declarations, a pump and callbacks released in reverse when an error leaves the
    block; one the code undeclared early (a token, say) is passed over."""
    from contextlib import closing

    import zenoh

    released = []
    with pytest.raises(RuntimeError, match="boom"), bus.Held() as kept:
        kept.callback(released.append, "last")
        token = kept.keep(session.liveliness().declare_token("test/held/token"))
        pump = kept.enter_context(closing(bus.Pump(bus.subscriber(session, "test/held/pump"))))
        sub = kept.keep(bus.subscriber(session, "test/held/sub"))
        token.undeclare()  # early: its exit passes it over
        raise RuntimeError("boom")
    assert released == ["last"] and not any(t.is_alive() for t in pump.threads)
    for entity in (token, sub):
        with pytest.raises(zenoh.ZError):
            entity.undeclare()  # undeclared already
