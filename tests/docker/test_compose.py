"""No Docker engine here: the compose file is checked by parsing, and every service's command
is parsed by the real CLI, so a renamed option fails here rather than on a cluster."""

from pathlib import Path

import typer
import yaml

from tether.cli import app

DOCKER = Path(__file__).resolve().parents[2] / "docker"


def compose():
    return yaml.safe_load((DOCKER / "compose.yaml").read_text())


def test_every_service_command_parses_with_the_cli():
    group = typer.main.get_command(app)
    services = compose()["services"]
    assert {"router", "world", "monitor", "agent-0", "agent-1"} <= set(services)
    for name, service in services.items():
        args = service["command"]
        command = group.get_command(None, args[0])
        assert command is not None, f"{name}: no `tether {args[0]}`"
        command.make_context(args[0], list(args[1:]))  # raises on an unknown option or bad value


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


def test_agents_cover_every_robot_of_the_paper_once():
    from tether.options import indices
    from tether.scenario import builtin

    services = compose()["services"]
    robots = [
        r
        for name, s in services.items()
        if name.startswith("agent")
        for r in indices(s["command"][s["command"].index("--robots") + 1])
    ]
    assert sorted(robots) == list(range(builtin("paper").robots))


def test_the_image_installs_every_package():
    text = (DOCKER / "Dockerfile").read_text()
    for package in ("tether", "agents", "world", "monitor"):
        assert f"COPY {package} ./{package}" in text
    assert 'ENTRYPOINT ["tether"]' in text
