"""The secure profile (docker/secure, docs/deploy.md) across network namespaces: a `tether router`
on host 0 listening on tls/<addr>:7447 only, with user/password authentication and the profile's
access control; the world and the monitor on host 1 and the agents on host 2, each a client with
its role's credential. Certificates come from docker/secure/make-certs.sh. The hosts and the
routers (the profile as shipped, and with mutual TLS) are conftest's `secure_lab`, shared by the
tests, each of which runs under a run name and writes its variant configs under names of its
own. Needs root."""

import functools
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT, positions
from hosts import wait_for

from tether.scenario import resolve
from tether.sim import simulate

pytestmark = [pytest.mark.network, pytest.mark.process]

SECURE = ROOT / "docker" / "secure"
CLIENTS = Path(__file__).with_name("secure_clients.py")
ROLES = ("world", "agent", "monitor")
TICKS = 60
PASSWORD = re.compile(r'password: "([^"]+)"')
MTLS = re.compile(r"^( *)// ((root_ca_certificate|enable_mtls|connect_certificate|connect_private_key): .*)$", re.M)
CREDENTIAL = re.compile(r"\n *auth: \{ usrpwd: \{[^}]*\} \},")


@functools.cache
def reference() -> np.ndarray:
    return simulate(resolve("paper"), ticks=TICKS, keep_positions=True).positions


class Profile:
    """The secure profile's files for one test: certificates made by the script (the router's
    naming host 0's address), the example credentials, and the configs of docker/secure with their
    paths moved into `folder`."""

    def __init__(self, hosts, folder: Path):
        self.hosts, self.folder, self.conf = hosts, folder, folder / "conf"
        self.endpoint = f"tls/{hosts.address(0)}:7447"
        subprocess.run(
            ["sh", SECURE / "make-certs.sh", folder / "certs", f"IP:{hosts.address(0)}"],
            check=True,
            capture_output=True,
        )
        shutil.copy(SECURE / "credentials.example.txt", folder / "credentials.txt")
        self.conf.mkdir()
        for name in ("router", *ROLES):
            self.config(name, (SECURE / f"{name}.json5").read_text())

    def config(self, name: str, text: str) -> Path:
        path = self.conf / f"{name}.json5"
        path.write_text(text.replace("/etc/tether/secure", str(self.folder)))
        return path

    def mutual(self) -> None:
        """Switch the configs to mutual TLS: uncomment the lines docs/deploy.md says to."""
        for name in ("router", *ROLES):
            text, n = MTLS.subn(r"\1\2", (SECURE / f"{name}.json5").read_text())
            assert n == (2 if name == "router" else 3), f"{name}.json5: {n} mutual TLS lines"
            self.config(name, text)

    def variant(self, role: str, name: str, credential: str | None) -> Path:
        """`role`'s config with another credential line (None: no credential at all)."""
        text = (SECURE / f"{role}.json5").read_text()
        changed, n = CREDENTIAL.subn("" if credential is None else f"\n    auth: {{ usrpwd: {credential} }},", text)
        assert n == 1, f"no credential line in {role}.json5"
        return self.config(name, changed)

    def password(self, role: str) -> str:
        return PASSWORD.search((SECURE / f"{role}.json5").read_text()).group(1)

    def client(self, role: str, config: Path | None = None) -> list[str]:
        """A tether process's options to be a client of the router with `role`'s config (or another)."""
        return [
            "--mode",
            "client",
            "--connect",
            self.endpoint,
            "--zenoh-config",
            str(config or self.conf / f"{role}.json5"),
        ]

    def router(self, env: dict | None = None) -> None:
        """Start the router on host 0 and wait until it listens (`env`: variables for its environment)."""
        log = self.folder / "router.log"
        with open(log, "wb") as out:
            proc = self.hosts.start(
                0, out, "router", "--listen", self.endpoint, "--zenoh-config", self.conf / "router.json5", env=env
            )
        wait_for(log, "listening", proc, seconds=20)

    def on(self, host: int, *command, timeout: float = 30) -> subprocess.CompletedProcess:
        """Run a command on a host to its end."""
        return subprocess.run(
            ["ip", "netns", "exec", self.hosts.names[host], *map(str, command)],
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=timeout,
        )

    def tether(self, host: int, *args, timeout: float = 30) -> subprocess.CompletedProcess:
        return self.on(host, sys.executable, "-m", "tether", *args, timeout=timeout)

    def connect(self, host: int, *configs: Path) -> dict[str, dict]:
        """Which configs open a client session with the router (secure_clients.py connect)."""
        done = self.on(host, sys.executable, CLIENTS, "connect", self.endpoint, *configs)
        assert done.returncode == 0, done.stderr[-2000:]
        return {entry["config"]: entry for entry in json.loads(done.stdout)}


@pytest.fixture
def profile(secure_lab):
    """The profile as shipped, its router listening (shared: conftest's `secure_lab`)."""
    return secure_lab[0]


def test_a_client_without_credentials_cannot_open_a_session(profile):
    """Without a user and password its session does not open: zenoh.open raises (the router closes
    the transport in answer to its first handshake message, InitSyn, which carries no user/password),
    so the client never gets as far as asking for the run's info. The same config with the world's
    credential opens. A tether process with it exits 1 before it does anything."""
    anonymous = profile.variant("world", "anonymous", None)
    opened = profile.connect(1, anonymous, profile.conf / "world.json5")
    assert not opened["anonymous.json5"]["opened"], opened
    assert "Unable to connect" in opened["anonymous.json5"]["error"], opened
    assert opened["world.json5"]["opened"], opened
    done = profile.tether(1, "agent", "--run", "secure", "--info-timeout", 5, *profile.client("agent", anonymous))
    assert done.returncode == 1 and "cannot connect to" in done.stderr, done.stderr[-2000:]


def test_a_wrong_password_is_refused(profile):
    """A wrong password, an unknown user, and another role's password under this role's name are
    refused while the session opens (in answer to the handshake's OpenSyn, where the user proves
    its password); only the role's own pair opens."""
    agent_password = profile.password("agent")
    configs = [
        profile.variant("world", "wrong-password", '{ user: "world", password: "not-the-password" }'),
        profile.variant("world", "unknown-user", f'{{ user: "intruder", password: "{profile.password("world")}" }}'),
        profile.variant("world", "another-roles-password", f'{{ user: "world", password: "{agent_password}" }}'),
        profile.conf / "world.json5",
    ]
    opened = profile.connect(2, *configs)
    assert [opened[c.name]["opened"] for c in configs] == [False, False, False, True], opened
    done = profile.tether(1, "world", "paper", "--run", "secure", *profile.client("world", configs[0]))
    assert done.returncode == 1 and "cannot connect to" in done.stderr, done.stderr[-2000:]


def test_mutual_tls_asks_each_client_for_a_certificate_of_the_ca(secure_lab, tmp_path):
    """The optional mutual TLS of docs/deploy.md: with its lines uncommented the router takes a
    client that shows its role's certificate and password, and refuses one with the password
    alone (no certificate) or with a certificate of another CA."""
    profile = secure_lab[1]  # (Profile.mutual, its router on port 7448)
    other = tmp_path / "other"
    subprocess.run(["sh", SECURE / "make-certs.sh", other], check=True, capture_output=True)
    plain = profile.config("world-no-certificate", (SECURE / "world.json5").read_text())
    mine = (profile.conf / "world.json5").read_text()
    own = str(profile.folder / "certs" / "world")
    assert mine.count(own) == 2, mine
    stranger = profile.config("world-other-ca", mine.replace(own, str(other / "world")))
    configs = [profile.conf / f"{role}.json5" for role in ROLES] + [plain, stranger]
    opened = profile.connect(1, *configs)
    assert [opened[c.name]["opened"] for c in configs] == [True, True, True, False, False], opened


def secure_run(profile: Profile, tmp_path: Path, run: str, forger: str | None = None) -> tuple[dict | None, str]:
    """A whole run under the profile: the world and the monitor on host 1, two agents on host 2,
    each with its role's credential. With `forger` (a role), secure_clients.py forges under that
    role's credential for ticks 3 to 12, from host 2 (agent) or host 1 (monitor), and the world
    waits for its probe as for a second monitor. Returns the forger's report (also in
    forger.json) and the end of the processes' output."""
    hosts, log = profile.hosts, tmp_path / "run.log"
    with open(log, "wb") as out:
        world = hosts.start(
            1,
            out,
            "world",
            "paper",
            "--ticks",
            TICKS,
            "--run",
            run,
            "--monitors",
            2 if forger else 1,
            "--summary",
            tmp_path / "world.json",
            "--start-timeout",
            60,
            "--deadline",
            10,  # a loaded machine holds no robot still: a tick ends when its commands are in
            *profile.client("world"),
        )
        monitor = hosts.start(
            1,
            out,
            "monitor",
            "--run",
            run,
            "--out",
            tmp_path / "run.mcap",
            "--summary",
            tmp_path / "monitor.json",
            *profile.client("monitor"),
        )
        for robots in ("0-15", "16-31"):
            hosts.start(2, out, "agent", "--run", run, "--robots", robots, *profile.client("agent"))
        forging = None
        if forger:
            forging = subprocess.Popen(
                [
                    *("ip", "netns", "exec", hosts.names[2 if forger == "agent" else 1], sys.executable),
                    *(str(CLIENTS), "forge", forger, run, profile.endpoint, str(profile.conf), "3", "13"),
                ],
                cwd=ROOT,
                stdout=subprocess.PIPE,
                stderr=out,
                text=True,
            )
            hosts.procs.append(forging)
        codes = world.wait(timeout=120), monitor.wait(timeout=60)
        report = json.loads(forging.communicate(timeout=30)[0]) if forging else None
    output = log.read_text(errors="replace")[-3000:]
    assert codes == (0, 0), output
    if report is not None:
        (tmp_path / "forger.json").write_text(json.dumps(report, indent=2))
    return report, output


def check_run(tmp_path: Path, output: str) -> None:
    """The run completed clean, and its trajectory is the library's, bit for bit."""
    status, summary = (json.loads((tmp_path / f"{p}.json").read_text()) for p in ("world", "monitor"))
    assert status["phase"] == "done" and status["tick"] == TICKS, output
    assert status["held_steps"] == 0 and status["rejected"] == {}, status  # the world judged only agents' commands
    assert summary["phase"] == "done" and summary["agents"] == 2 and summary["states_recorded"] == TICKS + 1
    assert summary["audited"] == TICKS * 32 and summary["unaudited"] == 0 and summary["violations"] == 0
    assert summary["rejected_messages"] == 0 and summary["disconnected_ticks"] == 0, summary
    logged, ticks = positions(tmp_path / "run.mcap")
    assert ticks == list(range(TICKS + 1))
    np.testing.assert_array_equal(logged, reference())


def test_a_secure_run_completes_and_equals_the_library(profile, tmp_path):
    check_run(tmp_path, secure_run(profile, tmp_path, "secure")[1])


def test_readings_and_states_forged_with_an_agent_credential_never_arrive(profile, tmp_path):
    """An agent's credential may put commands and stats only. Its forged reading of r000 and
    forged state, each for the current tick, leave its host (its publishers know of subscribers)
    and are dropped at the router: neither a subscriber with the monitor's credential (which may
    take in the whole run) nor one with an agent's takes any in, while every legitimate reading
    and state arrives, and the agent credential's allowed put (on another run) does too. The
    monitor rejected nothing and the run is the library's."""
    report, output = secure_run(profile, tmp_path, "forged-readings", "agent")
    assert report["done"] and report["sent"] and report["control_seen"], report
    assert report["forged"] == ["tether/forged-readings/robot/g0/r000/reading", "tether/forged-readings/world/state"]
    assert report["forged_count"] == 20, report  # a reading and a state for each of ticks 3..12
    assert report["arrived"] == {"monitor": [], "world": [], "agent": []}, report
    legit = report["legit"]
    assert legit["monitor_states"] == TICKS + 1 and legit["monitor_readings"] == TICKS, report
    assert legit["agent_readings"] == TICKS, report
    assert report["target_decisions"] == [], report  # its target never reached the world either
    check_run(tmp_path, output)


def test_a_command_forged_with_the_monitors_credential_never_arrives(profile, tmp_path):
    """The monitor's credential may not put commands. A well-formed command of r000 for the
    current tick in its claimant's name, and an agent's `commands` of the current tick, which the
    world would judge (take, or reject) if they came, leave the monitor's host and are dropped at
    the router: a subscriber with the world's credential, on the commands as the world subscribes,
    takes in every legitimate command of r000 (a row of its agent's `commands`) and none of the
    forged ones; the world judged nothing but the agents' commands (no rejection, no held step)
    and the trajectory is the library's."""
    report, output = secure_run(profile, tmp_path, "forged-commands", "monitor")
    assert report["done"] and report["sent"] and report["control_seen"], report
    assert report["forged"] == [
        "tether/forged-commands/agent/probe/commands",
        "tether/forged-commands/robot/g0/r000/command",
    ], report
    assert report["forged_count"] == 20, report
    assert report["arrived"] == {"monitor": [], "world": [], "agent": []}, report
    assert report["legit"]["world_commands"] == TICKS and report["legit"]["monitor_commands"] == TICKS, report
    # what the monitor's credential may put, a target, reaches the world, which judges it (refused:
    # 3 numbers in a 2D run) and publishes its decision
    assert report["target_decisions"] == [["secure-probe", False]], report
    check_run(tmp_path, output)


def test_compose_secure_is_the_layout_of_compose_with_each_roles_files():
    """docker/compose.secure.yaml (not run here: no docker daemon in the tests) has the services of
    compose.yaml, each role a client with its own config, mounted with the files that config names."""
    import yaml

    def defaults(text: str) -> str:  # ${NAME:-default} -> default, as compose does with NAME unset
        return re.sub(r"\$\{\w+:-([^}]*)\}", r"\1", text)

    plain, secure = (
        yaml.safe_load((ROOT / "docker" / name).read_text()) for name in ("compose.yaml", "compose.secure.yaml")
    )
    assert sorted(secure["services"]) == sorted(plain["services"])
    for name, service in secure["services"].items():
        command = service["command"]
        mounts = dict(reversed(defaults(volume).split(":")[:2]) for volume in service["volumes"])
        role = command[0] if command[0] in ("router", "world", "monitor") else "agent"
        assert command[0] == plain["services"][name]["command"][0], name
        config = command[command.index("--zenoh-config") + 1]
        assert config == f"/etc/tether/secure/{role}.json5", name
        assert (ROOT / "docker" / mounts[config]).resolve() == SECURE / f"{role}.json5", name
        if role == "router":
            assert command[command.index("--listen") + 1].startswith("tls/"), command
        else:
            assert command[command.index("--mode") + 1] == "client" and "--connect" not in command, command
            assert service["depends_on"] == {"router": {"condition": "service_healthy"}}, name
        text = re.sub(r"//.*", "", (SECURE / f"{role}.json5").read_text())  # what is not commented out
        named = set(re.findall(r'"(/etc/tether/secure/[^"]+)"', text))
        assert named and named <= set(mounts), (name, named - set(mounts))
