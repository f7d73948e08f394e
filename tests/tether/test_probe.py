"""A refused session in tether's words (tether.probe): zenoh's connection warnings, as zenoh 1.x
prints them (the lines below were seen with RUST_LOG=warn), mapped to one cause per endpoint; the
router's dictionary checked line by line (tether.bus.dictionary)."""

import json

import pytest
import zenoh

from tether import bus, probe
from tether.errors import ConfigError

AT = " at /root/.cargo/git/checkouts/zenoh-9c599d5ef3e0480e/cc83980/io/zenoh-transport/src/unicast/manager.rs:385."
SEEN = {  # zenoh's text after "Unable to connect to <endpoint>! " -> tether's words
    "Received a close message (reason GENERIC) in response to an OpenSyn on: TransportLinkUnicast { link: ... }": (
        "authentication refused: wrong user or password"
    ),
    "Received a close message (reason 0) in response to an InitSyn on: tls/127.0.0.1:36270 => tls/127.0.0.1:17447": (
        "refused at the first handshake message: no user and password (the router asks for one)"
    ),
    "received fatal alert: CertificateRequired": (
        "certificate refused: the router asks for a client certificate (mutual TLS) and none was shown"
    ),
    "received fatal alert: UnknownCA": "certificate refused by the router (TLS alert UnknownCA)",
    "Read error on TCP link 127.0.0.1:45142 => 127.0.0.1:17447: early eof": (
        "the listener closed the link at once: a protocol mismatch (tcp/ against a TLS listener?)"
    ),
    "Can not create a new TLS link bound to IpAddress(V4(Ipv4Addr([127, 0, 0, 1]))): "
    "[127.0.0.1:17449: Connection refused (os error 111)": "nothing listening (connection refused)",
    "Unsupported protocol: tcp. Supported protocols are: [Tls]": (
        "protocol tcp is not enabled by the configuration (transport/link/protocols)"
    ),
}


@pytest.mark.parametrize("text", SEEN)
def test_each_cause_in_tethers_words(text):
    assert probe.cause(text + AT) == SEEN[text]


def test_the_log_gives_a_cause_per_endpoint_and_the_summary_line_none():
    log = "\n".join(
        [
            "\x1b[2m2026-12-24T23:45:06Z\x1b[0m \x1b[33m WARN\x1b[0m zenoh::net::runtime::orchestrator: "
            "Unable to connect to tls/10.0.0.1:7447! received fatal alert: CertificateRequired" + AT,
            "2026-12-24T23:45:06Z  WARN zenoh::net::runtime::orchestrator: Unable to connect to "
            "tcp/10.0.0.2:7447! Can not create a new TCP link: Connection refused (os error 111)" + AT,
            "2026-12-24T23:45:06Z  WARN zenoh::net::runtime::orchestrator: Unable to connect to any of "
            "[Single(tls/10.0.0.1:7447)]!" + AT,
        ]
    )
    found = probe.causes(log)
    assert list(found) == ["tls/10.0.0.1:7447", "tcp/10.0.0.2:7447"]
    assert found["tcp/10.0.0.2:7447"] == "nothing listening (connection refused)"


def test_an_unknown_cause_is_zenohs_text_without_source_paths():
    assert probe.cause("something new happened" + AT) == "something new happened"
    assert ".rs" not in probe.clean("Unable to connect to any of [Single(tcp/1.2.3.4:7447)]!" + AT)


def test_nothing_listening_on_loopback_in_one_line():
    conf = bus.config("client", [], ["tcp/127.0.0.1:9"])  # port 9 (discard): nothing listens in the tests
    with pytest.raises(ConfigError) as caught, bus.open_session(conf):
        pass
    assert str(caught.value) == "cannot connect to tcp/127.0.0.1:9: nothing listening (connection refused)"


def router_with(tmp_path, text: str) -> zenoh.Config:
    path = tmp_path / "credentials.txt"
    path.write_text(text)
    conf = zenoh.Config()
    conf.insert_json5("transport/auth/usrpwd/dictionary_file", json.dumps(str(path)))
    return conf


@pytest.mark.parametrize(
    ("text", "line", "problem"),
    [("world:a\nagent\n", 2, "no ':'"), ("\n:secret\n", 2, "an empty user"), ("world:\n", 1, "an empty password")],
)
def test_a_bad_dictionary_line_is_named_and_not_shown(tmp_path, text, line, problem):
    with pytest.raises(ConfigError) as caught:
        bus.dictionary(router_with(tmp_path, text))
    message = str(caught.value)
    assert f"line {line}: not user:password ({problem}" in message and "secret" not in message


def test_a_good_dictionary_and_none_pass(tmp_path):
    bus.dictionary(router_with(tmp_path, "world:a\n\nagent:b:c\n"))
    bus.dictionary(zenoh.Config())
