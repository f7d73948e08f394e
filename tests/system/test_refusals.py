"""A refused connection in tether's words, and no credential in any output, across network
namespaces under the secure profile (docker/secure, docs/deploy.md "When a client is refused").

Two routers on host 0 (conftest's `secure_lab`): the profile as shipped (TLS, user and password)
on port 7447 and the same with mutual TLS on 7448. Each refusal cause gives one line, `error:
cannot connect to ENDPOINT: CAUSE`, with no Rust source path in it (tether.probe reads the cause
from zenoh's log). Needs root."""

import re

import pytest
from test_secure import ROLES, Profile

pytestmark = [pytest.mark.network, pytest.mark.process]


def refused(profile: Profile, *args) -> str:
    """The one line an agent on host 2 ends with when its session does not open (exit code 1)."""
    done = profile.tether(2, "agent", "--run", "refused", "--info-timeout", 5, *args, timeout=60)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 1 and lines, done.stderr[-2000:]
    assert not re.search(r"\.rs\b|/root/\.cargo|Single\(", done.stderr), done.stderr[-2000:]
    for role in ROLES:
        assert profile.password(role) not in done.stdout + done.stderr
    return lines[-1]


def agent(profile: Profile, config, endpoint: str | None = None) -> list[str]:
    return ["--mode", "client", "--zenoh-config", str(config), "--connect", endpoint or profile.endpoint]


def test_a_wrong_password(secure_lab):
    plain, _ = secure_lab
    wrong = plain.variant("agent", "agent-wrong", '{ user: "agent", password: "not-the-password" }')
    line = refused(plain, *agent(plain, wrong))
    assert line == f"error: cannot connect to {plain.endpoint}: authentication refused: wrong user or password"


def test_no_credentials(secure_lab):
    plain, _ = secure_lab
    anonymous = plain.variant("agent", "agent-anonymous", None)
    line = refused(plain, *agent(plain, anonymous))
    assert line == (
        f"error: cannot connect to {plain.endpoint}: refused at the first handshake message: "
        "no user and password (the router asks for one)"
    )


def test_a_missing_client_certificate(secure_lab):
    _, mutual = secure_lab
    no_certificate = mutual.config("agent-no-certificate", (mutual.conf / "agent.json5").read_text())
    text = no_certificate.read_text()
    no_certificate.write_text(re.sub(r"\n *(enable_mtls|connect_certificate|connect_private_key): [^\n]*", "", text))
    line = refused(mutual, *agent(mutual, no_certificate))
    assert line == (
        f"error: cannot connect to {mutual.endpoint}: certificate refused: the router asks for a client "
        "certificate (mutual TLS) and none was shown"
    )


def test_plain_tcp_against_the_tls_listener(secure_lab):
    plain, _ = secure_lab
    endpoint = plain.endpoint.replace("tls/", "tcp/")
    line = refused(plain, "--mode", "client", "--connect", endpoint)
    assert line == (
        f"error: cannot connect to {endpoint}: the listener closed the link at once: a protocol mismatch "
        "(tcp/ against a TLS listener?)"
    )


def test_nothing_listening(secure_lab):
    plain, _ = secure_lab
    endpoint = plain.endpoint.replace(":7447", ":7449")
    line = refused(plain, *agent(plain, plain.conf / "agent.json5", endpoint))
    assert line == f"error: cannot connect to {endpoint}: nothing listening (connection refused)"


def test_no_output_of_any_process_holds_a_password_at_any_zenoh_log_level(secure_lab, tmp_path):
    """With RUST_LOG=trace (which prints every level the guide allows, debug among them: zenoh's
    session prints its configuration at debug) a whole run under the profile, router, world,
    monitor and agent, and a client refused for a wrong password, print no password of the
    profile, nor the wrong one, nor a line of the dictionary."""
    plain, _ = secure_lab
    profile = Profile(plain.hosts, tmp_path)
    profile.endpoint = f"tls/{plain.hosts.address(0)}:7450"
    loud = {"RUST_LOG": "trace"}
    profile.router(env=loud)
    hosts, log = profile.hosts, tmp_path / "run.log"
    with open(log, "wb") as out:
        common = ("--run", "loud", *profile.client("world"))
        world = hosts.start(
            1, out, "world", "paper", "--ticks", 3, "--monitors", 1, "--deadline", 10, *common, env=loud
        )
        monitor = hosts.start(
            1, out, "monitor", "--run", "loud", "--out", tmp_path / "loud.mcap", *profile.client("monitor"), env=loud
        )
        agent_ = hosts.start(2, out, "agent", "--run", "loud", *profile.client("agent"), env=loud)
        codes = [p.wait(timeout=120) for p in (world, monitor, agent_)]
    wrong = profile.variant("agent", "agent-wrong", '{ user: "agent", password: "not-the-password" }')
    refused_ = profile.on(
        2,
        "env",
        "RUST_LOG=debug",
        *(__import__("sys").executable, "-m", "tether", "agent", "--run", "loud"),
        *profile.client("agent", wrong),
        timeout=60,
    )
    text = log.read_text(errors="replace") + (tmp_path / "router.log").read_text(errors="replace")
    text += refused_.stdout + refused_.stderr
    assert codes == [0, 0, 0], text[-3000:]
    assert "zenoh::api::session" in text and "TRACE" in text, "zenoh's log was not on"
    assert refused_.returncode == 1 and "authentication refused" in refused_.stderr, refused_.stderr[-2000:]
    secrets = [profile.password(role) for role in ROLES] + ["not-the-password"]
    secrets += [line.strip() for line in (tmp_path / "credentials.txt").read_text().splitlines() if line.strip()]
    assert [s for s in secrets if s in text] == []
