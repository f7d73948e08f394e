"""An agent's claim tokens on a real zenoh session (loopback, no scouting): one token per run of
its robots in a key group, and a release that never leaves a robot it keeps unclaimed."""

import time

import pytest
import zenoh

from tether import bus
from tether.agents.node import Bus
from tether.wire import claims, keys

pytestmark = pytest.mark.network
RUN, N = "tok", 600  # three key groups: 0-255, 256-511, 512-599


def seen(sub, holders: claims.Holders, owners: list[set[int]], until: float) -> None:
    """Apply the liveliness samples that came, noting the owned robots after each."""
    while time.monotonic() < until:
        sample = sub.handler.try_recv()
        if sample is None:
            time.sleep(0.01)
            continue
        holders.update(str(sample.key_expr), sample.kind == zenoh.SampleKind.PUT)
        owners.append(set(holders.owners))


def test_an_agent_holds_a_token_per_run_and_keeps_its_robots_claimed_through_a_release():
    with bus.open_session(bus.config("peer", ["tcp/127.0.0.1:0"])) as session, bus.Held() as held:
        sub = session.liveliness().declare_subscriber(keys.claims(RUN), zenoh.handlers.FifoChannel(1024), history=True)
        agent = Bus(session, RUN, N, "a1", held=held)
        agent.claim(list(range(10, 600)))
        agent.announce()  # (the tokens, once its subscribers are up)
        assert sorted(agent.tokens) == [(10, 255), (256, 511), (512, 599)]
        holders, owners = claims.Holders(RUN, N), []
        seen(sub, holders, owners, time.monotonic() + 1.0)
        assert owners[-1] == set(range(10, 600)) and len(owners) == 3
        agent.release([300])
        assert sorted(agent.tokens) == [(10, 255), (256, 299), (301, 511), (512, 599)]
        kept, after = set(range(10, 600)) - {300}, len(owners)
        seen(sub, holders, owners, time.monotonic() + 1.0)
        assert owners[-1] == kept
        assert all(kept <= o for o in owners[after:])  # no robot kept was ever unclaimed
