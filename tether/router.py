"""A zenoh router in a Python session: routes for clients on other hosts (no zenohd needed)."""

from __future__ import annotations

import logging
import time

import zenoh

from tether import bus

log = logging.getLogger("tether.router")


def main(conf: zenoh.Config, until: float | None = None) -> None:
    """Route until interrupted (or for `until` seconds)."""
    conf.insert_json5("mode", '"router"')
    bus.dictionary(conf)
    with bus.open_session(conf) as session:
        log.info("router %s listening on %s", session.zid(), ", ".join(bus.endpoints(conf, "listen")) or "no endpoint")
        started = time.monotonic()
        try:
            while until is None or time.monotonic() - started < until:
                time.sleep(0.2)
        except KeyboardInterrupt:
            log.info("router interrupted")
