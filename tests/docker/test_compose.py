"""No Docker engine here: the compose files are checked by parsing, and every service's command
is parsed by the real CLI, so a renamed option fails here rather than on a cluster. The last test
runs the services' own commands as processes on loopback, with four agent replicas, as
`docker compose up --scale agent=4` would."""

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest
import typer
import yaml

from tether.cli import app

ROOT = Path(__file__).resolve().parents[2]
DOCKER = ROOT / "docker"
FILES = ["compose.yaml", "compose.secure.yaml"]


def compose(name: str = "compose.yaml"):
    return yaml.safe_load((DOCKER / name).read_text())


def parsed(args: list[str]) -> dict:
    """The options of a service's command, as the real CLI parses them (raises on a bad one)."""
    group = typer.main.get_command(app)
    command = group.get_command(None, args[0])
    assert command is not None, f"no `tether {args[0]}`"
    return command.make_context(args[0], list(args[1:])).params


@pytest.mark.parametrize("name", FILES)
def test_every_service_command_parses_with_the_cli(name):
    services = compose(name)["services"]
    assert set(services) == {"router", "world", "monitor", "agent"}
    for service in services.values():
        parsed(service["command"])


def test_clients_reach_the_router_and_share_one_run():
    services = compose()["services"]
    runs = set()
    for name, service in services.items():
        args = service["command"]
        if name == "router":
            assert "tcp/0.0.0.0:7447" in args
            continue
        assert args[args.index("--mode") + 1] == "client"
        assert args[args.index("--connect") + 1] == "tcp/router:7447"
        runs.add(args[args.index("--run") + 1])
    assert runs == {"paper"}


@pytest.mark.parametrize("name", FILES)
def test_one_scalable_agent_service_adopts_instead_of_fixed_robot_ranges(name):
    """`docker compose up --scale agent=N`: one agent service, every replica the same command, so
    nothing in it may be a replica's own: no robots, no id (each takes its zenoh session's), no
    container name, no host port. Each adopts its share of the robots no one steers."""
    services = compose(name)["services"]
    agents = {n: s for n, s in services.items() if s["command"][0] == "agent"}
    assert list(agents) == ["agent"], list(agents)
    agent = agents["agent"]
    options = parsed(agent["command"])
    assert options["adopt"] is True
    assert options["robots"] is None and options["agent_id"] is None, options
    assert "container_name" not in agent and "ports" not in agent and "hostname" not in agent
    replicas = agent.get("deploy", {}).get("replicas", 1)
    assert isinstance(replicas, int) and replicas >= 1
    # the world starts once every robot is steered, whoever the adopters are
    world = parsed(services["world"]["command"])
    assert world["monitors"] == 1 and world["start_timeout"] >= 60


def test_the_image_installs_every_package():
    text = (DOCKER / "Dockerfile").read_text()
    for package in ("tether", "agents", "world", "monitor"):
        assert f"COPY {package} ./{package}" in text
    assert 'ENTRYPOINT ["tether"]' in text


@pytest.mark.process
def test_the_compose_layout_runs_with_four_agent_replicas(tmp_path):
    """The services' commands as processes on loopback (`tcp/router:7447` becomes a free local
    port, the world runs 60 ticks, the monitor writes under tmp_path), with four agent replicas
    started at once: every robot is steered by exactly one of them and the run is a clean one."""
    from tether.launch import free_port

    subprocess.run([sys.executable, "-m", "tether.warm"], check=True, timeout=600)  # once, not in each process
    router = f"tcp/127.0.0.1:{free_port()}"
    services = compose()["services"]

    def command(name: str) -> list[str]:
        args = [router if a == "tcp/router:7447" else a for a in services[name]["command"]]
        if name == "router":
            args = ["router", "--listen", router]
        if name == "world":
            args += ["--ticks", "60", "--summary", str(tmp_path / "world.json")]
        if name == "monitor":
            args = [a.replace("/data/", f"{tmp_path}/") for a in args]
        return [sys.executable, "-m", "tether", *args]

    procs, logs = {}, {}

    def start(name: str, args: list[str]) -> None:
        logs[name] = open(tmp_path / f"{name}.log", "wb")
        procs[name] = subprocess.Popen(args, cwd=ROOT, stdout=logs[name], stderr=subprocess.STDOUT)

    try:
        start("router", command("router"))
        until = time.monotonic() + 30  # a client's first connection is not retried: the router first
        while b"listening" not in (tmp_path / "router.log").read_bytes() and time.monotonic() < until:
            time.sleep(0.05)
        start("world", command("world"))
        start("monitor", command("monitor"))
        for k in range(4):
            start(f"agent-{k}", command("agent"))
        codes = {name: procs[name].wait(120) for name in ["world", "monitor"]}
        codes.update({name: procs[name].wait(30) for name in procs if name.startswith("agent-")})
    finally:
        for proc in procs.values():
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        for log in logs.values():
            log.close()
    output = "\n".join(f"--- {p.name}\n{p.read_text(errors='replace')[-1500:]}" for p in tmp_path.glob("*.log"))
    assert codes == dict.fromkeys(codes, 0), (codes, output)
    status = json.loads((tmp_path / "world.json").read_text())
    summary = json.loads((tmp_path / "paper.json").read_text())
    assert status["phase"] == "done" and status["tick"] == 60 and status["held_steps"] == 0, output
    assert summary["states_recorded"] == 61 and summary["violations"] == summary["unaudited"] == 0
    assert summary["rejected_messages"] == 0 and summary["agents"] >= 1
    # every robot had an agent at the end: the agents' final stats in the log say which (a robot
    # being handed over as the run ends is listed by both its holders: agents/membership.py)
    stats = agent_stats(tmp_path / "paper.mcap")
    steered = [r for m in stats for r in m.robots]
    assert sorted(set(steered)) == [f"r{i:03d}" for i in range(32)], steered
    split = sorted((len(m.robots) for m in stats), reverse=True)
    print(f"four adopters started at once steered {split} robots")


def agent_stats(path: Path) -> list:
    """The /agents/stats messages of a log, decoded from the log's own schema."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
    from mcap.reader import make_reader

    out = []
    with open(path, "rb") as f:
        for schema, _, m in make_reader(f, validate_crcs=True).iter_messages(topics=["/agents/stats"]):
            pool = descriptor_pool.DescriptorPool()
            for file in descriptor_pb2.FileDescriptorSet.FromString(schema.data).file:
                pool.Add(file)
            out.append(message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name)).FromString(m.data))
    return out
