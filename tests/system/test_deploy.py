"""docs/deploy.md's commands, as the guide writes them, run across network namespaces: the router
on host 0, the world and the monitor on host 1, the agents on host 2, in the open profile and in
the secure one (certificates, credentials and configs made by the guide's own commands). The
commands are read from the guide's code blocks, so the guide cannot drift from the code; the only
changes are the router's address for `R`, the test's folder for the files, and a short run
(`--ticks`). Each run must end clean with the library's trajectory. The guide's statements about
defaults (the mode and endpoints taken from a config file, the router's endpoints without one)
are tested after. Needs root."""

import functools
import json
import re
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT, positions
from hosts import wait_for

from tether import bus
from tether.scenario import resolve
from tether.sim import simulate

pytestmark = [pytest.mark.network, pytest.mark.process]
GUIDE = ROOT / "docs" / "deploy.md"
TICKS = 20
HOST = {"router": 0, "world": 1, "monitor": 1, "agent": 2}


@functools.cache
def reference() -> np.ndarray:
    return simulate(resolve("paper"), ticks=TICKS, keep_positions=True).positions


def blocks(heading: str) -> list[str]:
    """The ```sh blocks of the guide's section `heading` (up to the next heading of its level or
    above, outside code blocks), each as its text."""
    level = len(heading) - len(heading.lstrip("#"))
    found, inside, fence, block = [], False, False, []
    for line in GUIDE.read_text().splitlines():
        if line.startswith("```"):
            if fence and inside and block is not None:
                found.append("\n".join(block) + "\n")
            fence, block = not fence, [] if line.strip() == "```sh" else None
            continue
        if fence:
            if block is not None:
                block.append(line)
            continue
        if line == heading:
            inside = True
        elif inside and re.match(rf"#{{1,{level}}} ", line):
            break
    return found


def lines(block: str) -> list[str]:
    """A block's commands, without comments."""
    return [line.split("#")[0].strip() for line in block.splitlines() if line.split("#")[0].strip()]


def run_commands(hosts, folder: Path, commands: list[str], files: dict[str, Path]) -> str:
    """Start the guide's `tether ...` commands on their hosts (the router first, once it listens),
    with `R` the router's address and the files of `files` put where they are; the end of their
    output once the world and the monitor are done."""
    log = folder / "run.log"
    procs = {}
    with open(log, "wb") as out:
        for command in commands:
            args = shlex.split(command.replace("R:7447", f"{hosts.address(0)}:7447"))
            assert args[0] == "tether", command
            args = [str(files.get(a, a)) for a in args[1:]]
            role = args[0]
            if role == "world":
                args += ["--ticks", str(TICKS), "--deadline", "10"]  # a short run; a loaded machine holds no robot
            procs.setdefault(role, []).append(hosts.start(HOST[role], out, *args))
            if role == "router":
                wait_for(log, "listening on", procs["router"][0])
        codes = [p.wait(timeout=180) for p in procs["world"] + procs["monitor"] + procs["agent"]]
    output = log.read_text(errors="replace")
    assert codes == [0] * len(codes), output[-3000:]
    return output


def check(mcap: Path, output: str) -> None:
    logged, ticks = positions(mcap)
    assert ticks == list(range(TICKS + 1)), output[-3000:]
    np.testing.assert_array_equal(logged, reference())


def test_the_open_profile_as_the_guide_writes_it(hosts, tmp_path):
    (block,) = blocks("## The open profile")[:1]
    commands = lines(block)
    assert [shlex.split(c)[1] for c in commands] == ["router", "world", "agent", "agent", "monitor"], commands
    output = run_commands(hosts, tmp_path, commands, {"paper.mcap": tmp_path / "paper.mcap"})
    assert "listening on tcp/0.0.0.0:7447" in output
    check(tmp_path / "paper.mcap", output)


def test_the_secure_profile_as_the_guide_writes_it(hosts, tmp_path):
    address = hosts.address(0)
    (certs,) = blocks("### 1. Certificates")
    (make,) = lines(certs)
    make = make.replace(" OUT ", f" {tmp_path / 'certs'} ").replace("IP:192.0.2.10", f"IP:{address}")
    subprocess.run(["sh", "-c", make], cwd=ROOT, check=True, capture_output=True)
    (tmp_path / "docker").symlink_to(ROOT / "docker")  # the commands name docker/secure/<role>.json5
    for block in blocks("### 2. Credentials, one per role"):
        done = subprocess.run(["sh", "-e", "-c", block], cwd=tmp_path, capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
    dictionary = (tmp_path / "credentials.txt").read_text().splitlines()
    assert [line.split(":")[0] for line in dictionary] == ["world", "agent", "monitor"]
    files = {}
    for role in ("router", "world", "agent", "monitor"):  # 3. Paths: the files are under the test's folder
        source = tmp_path / f"{role}.json5" if role != "router" else ROOT / "docker" / "secure" / "router.json5"
        text = source.read_text().replace("/etc/tether/secure", str(tmp_path))
        if role != "router":
            password = dict(line.split(":", 1) for line in dictionary)[role]
            assert f'password: "{password}"' in text, role  # the guide's command put it there
            assert (source.stat().st_mode & 0o777) == 0o600, role
        (tmp_path / "conf").mkdir(exist_ok=True)
        files[f"{role}.json5"] = tmp_path / "conf" / f"{role}.json5"
        files[f"{role}.json5"].write_text(text)
    files["paper.mcap"] = tmp_path / "paper.mcap"
    commands = lines(blocks("### 4. Running each role")[0])
    assert [shlex.split(c)[1] for c in commands] == ["router", "world", "agent", "agent", "monitor"], commands
    output = run_commands(hosts, tmp_path, commands, files)
    assert "listening on tls/0.0.0.0:7447" in output  # the file's endpoints, without --listen
    check(tmp_path / "paper.mcap", output)
    for line in dictionary:
        assert line.split(":", 1)[1] not in output


def test_the_guides_defaults():
    """Without a file a process is a peer and the router listens on tcp/0.0.0.0:7447; with a role
    config, the file's mode (client) and endpoints, which --mode and --connect override."""
    config = ROOT / "docker" / "secure" / "agent.json5"
    mode = lambda conf: json.loads(conf.get_json("mode"))  # noqa: E731
    assert mode(bus.config()) == "peer"
    assert mode(bus.config(file=config)) == "client"
    assert mode(bus.config("peer", file=config)) == "peer"
    assert bus.endpoints(bus.config(file=config), "connect") == ["tls/router:7447"]
    assert bus.endpoints(bus.config(connect=["tls/R:7447"], file=config), "connect") == ["tls/R:7447"]
    router_file = ROOT / "docker" / "secure" / "router.json5"
    assert bus.endpoints(bus.config("router", file=router_file), "listen") == ["tls/0.0.0.0:7447"]
    done = subprocess.run(
        [sys.executable, "-m", "tether", "router", "--help"], capture_output=True, text=True, cwd=ROOT, timeout=60
    )
    options = re.findall(r"^\s+(--[\w-]+)", done.stdout, re.M)
    assert done.returncode == 0 and "--mode" not in options, options  # a router, whatever the file says


def test_a_bare_router_listens_on_tcp_7447(hosts, tmp_path):
    log = tmp_path / "router.log"
    with open(log, "wb") as out:
        proc = hosts.start(0, out, "router")
    wait_for(log, "listening on", proc)
    assert "listening on tcp/0.0.0.0:7447" in log.read_text()


def test_adopters_on_two_hosts_as_the_guide_writes_them(hosts, tmp_path):
    """The guide's `tether agent --adopt --run paper ...` (with the open profile's flags for the
    `...`) on hosts 1 and 2: the run ends, and the two adopters steer 16 robots each at its end."""
    (block,) = blocks("## The open profile")[:1]
    text = GUIDE.read_text()
    adopt = re.search(r"`(tether agent --adopt --run paper) \.\.\.`", text).group(1)
    flags = "--mode client --connect tcp/R:7447"
    commands = [c for c in lines(block) if shlex.split(c)[1] != "agent"]
    commands.insert(2, f"{adopt} {flags} --id a-adopter")
    commands.insert(2, f"{adopt} {flags} --id z-adopter")
    HOST_OF = {"a-adopter": 1}
    log = tmp_path / "run.log"
    procs = []
    with open(log, "wb") as out:
        for command in commands:
            args = shlex.split(command.replace("R:7447", f"{hosts.address(0)}:7447"))[1:]
            args = [str(tmp_path / "paper.mcap") if a == "paper.mcap" else a for a in args]
            if args[0] == "world":
                args += ["--ticks", str(TICKS), "--deadline", "10"]
            host = HOST_OF.get(args[-1], HOST[args[0]])
            agent_log = tmp_path / f"{args[-1]}.log" if args[0] == "agent" else None
            if agent_log is not None:
                with open(agent_log, "wb") as own:
                    procs.append(hosts.start(host, own, *args))
            else:
                procs.append(hosts.start(host, out, *args))
            if args[0] == "router":
                wait_for(log, "listening on", procs[0])
        codes = [p.wait(timeout=180) for p in procs[1:]]
    assert codes == [0] * len(codes), log.read_text(errors="replace")[-3000:]
    steers = {}
    for name in ("a-adopter", "z-adopter"):
        found = re.findall(r"now steers (\d+)", (tmp_path / f"{name}.log").read_text())
        steers[name] = int(found[-1]) if found else 0
    assert steers == {"a-adopter": 16, "z-adopter": 16}, steers
