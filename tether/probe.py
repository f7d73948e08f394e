"""Why a zenoh session did not open, in tether's words.

zenoh's exception says only `Unable to connect to any of [Single(tls/…:7447)]!` and a Rust source
location, whatever the cause; its log says the cause, one warning per endpoint from
`zenoh::net::runtime::orchestrator` (`Unable to connect to tls/…:7447! <cause> at <source>`). A
process keeps zenoh's log off (or at the operator's RUST_LOG), so when its session does not open,
`diagnose` opens the same configuration once more in a child (`python -m tether.probe`, the
configuration on its stdin, never on a command line) with that one warning on, and `cause` maps
each endpoint's warning to a short phrase. The child's log level prints no configuration, so no
credential passes through it."""

from __future__ import annotations

import os
import re
import subprocess
import sys

LOG = "zenoh::net::runtime::orchestrator=warn"
"""The child's zenoh log: the orchestrator's warnings alone (a warning names an endpoint and its cause)."""
_ANSI = re.compile(r"\x1b\[[0-9;]*m")
_SOURCE = re.compile(r"\s*\bat /\S+?\.rs:\d+\.?")
_WARNING = re.compile(r"Unable to connect to (?!any of)(\S+)! (.*)$")
CAUSES = (  # (pattern in zenoh's words, tether's words), first match wins
    (r"in response to an OpenSyn", "authentication refused: wrong user or password"),
    (
        r"in response to an InitSyn",
        "refused at the first handshake message: no user and password (the router asks for one)",
    ),
    (
        r"CertificateRequired",
        "certificate refused: the router asks for a client certificate (mutual TLS) and none was shown",
    ),
    (r"alert: (\w+)", "certificate refused by the router (TLS alert {0})"),
    (
        r"invalid peer certificate: (\w+)",
        "the router's certificate is not trusted ({0}): check root_ca_certificate and the endpoint's host",
    ),
    (r"Unsupported protocol: (\w+)", "protocol {0} is not enabled by the configuration (transport/link/protocols)"),
    (
        r"early eof|Connection reset",
        "the listener closed the link at once: a protocol mismatch (tcp/ against a TLS listener?)",
    ),
    (r"Connection refused", "nothing listening (connection refused)"),
    (r"timed out|os error 110", "no answer (timed out)"),
    (r"No route to host|Network is unreachable|os error 113|os error 101", "host unreachable"),
)


def clean(text: str) -> str:
    """zenoh's text without terminal colours or Rust source locations, on one line."""
    return " ".join(_SOURCE.sub("", _ANSI.sub("", text)).split())


def cause(text: str) -> str:
    """tether's words for the cause in one of zenoh's connection warnings (its text after the '!')."""
    for pattern, words in CAUSES:
        m = re.search(pattern, text)
        if m:
            return words.format(*m.groups())
    return clean(text)[:200] or "refused"


def causes(log: str) -> dict[str, str]:
    """endpoint -> cause, from a zenoh log with the orchestrator's warnings (the last per endpoint)."""
    out = {}
    for line in _ANSI.sub("", log).splitlines():
        m = _WARNING.search(line)
        if m:
            out[m.group(1)] = cause(m.group(2))
    return out


def diagnose(config: str, timeout: float = 30.0) -> dict[str, str]:
    """endpoint -> cause, from one more attempt to open a session with `config` (zenoh's json5) in
    a child process; empty if the child could not tell (or opened the session this time)."""
    env = {**os.environ, "RUST_LOG": LOG, "NO_COLOR": "1"}
    try:
        command = [sys.executable, "-m", "tether.probe"]
        done = subprocess.run(command, input=config, capture_output=True, text=True, timeout=timeout, env=env)
    except (OSError, subprocess.TimeoutExpired):
        return {}
    return causes(done.stdout + done.stderr)  # (zenoh logs on stdout)


def main() -> int:
    import zenoh

    zenoh.init_log_from_env_or("error")
    try:
        zenoh.open(zenoh.Config.from_json5(sys.stdin.read())).close()
    except zenoh.ZError:
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
