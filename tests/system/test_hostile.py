"""Hostile traffic with real processes (issue 15): a world, two agents and a monitor on loopback,
attacked during the run by a rogue agent that takes robots already claimed (its id sorts before
their owner's: it owns them by the smallest-id rule and steers them with the real law), a rogue
whose id sorts after (it commands three times the law's step, and is never obeyed), a flood of
garbage on every key, malformed and forged readings, commands, states, statuses and stats,
commands for other ticks and robots, oversize payloads (10 MB, a reading of 10^6 rows), claims on
robots the run has not, and a second world on the same run.

The world waits at one tick (the owning rogue holds its commands) while the flood comes, so which
process rejects what, and why, is exact. The run's result must be a clean run's: positions bit for
bit those of `tether.sim.simulate`, nothing held, every step audited; and every rejection must be
counted by reason, in the world's status, in each agent's stats and in the monitor's summary.

With TETHER_RELIABILITY set, one JSON line per class of bad input is appended to that file:
{"test", "class", "tried": messages sent, "rejected": {"<process>/<reason>": n}, "lost": n}, where
a process is `world`, `monitor` or `agent:<id>`. A class's `lost` is 0 when every process counted
exactly the rejections expected of it, by reason (then nothing forged got through and nothing was
dropped unseen), and null otherwise (processes count by reason, not by class). A last line of
class `run` has as `lost` the held steps, the states off the simulator's or not recorded, the
steps not audited or over their bound, and the rejections miscounted, all summed: the goal is 0."""

import json
import os
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest
from conftest import ROOT, messages, positions, processes_of, tether
from conftest import logged as start

from tether.launch import free_port
from tether.scenario import resolve
from tether.sim import simulate
from tether.wire import keys

pytestmark = pytest.mark.process
TICKS, GATE = 100, 30
REAL = {"m-agent0": "0-15", "m-agent1": "16-31"}
ROGUES = {"a-rogue": ("16-19", 1.0), "z-rogue": ("0-3", 3.0)}  # a- sorts before m-agent1, z- after m-agent0
FORGED_ON = [*range(8, 16), *range(24, 32)]  # robots whose readings only the real agents take


def hostile(log: Path, *args, stdin=subprocess.DEVNULL):
    with open(log, "w") as err:
        return subprocess.Popen(
            [sys.executable, ROOT / "tests" / "system" / "hostile.py", *map(str, args)],
            cwd=ROOT,
            stdin=stdin,
            stdout=subprocess.PIPE,
            stderr=err,
            text=True,
        )


def line_of(proc, wanted: str) -> str:
    for line in proc.stdout:
        if line.strip() == wanted:
            return line
    raise AssertionError(f"{proc.args[2:4]} ended (exit {proc.wait()}) before saying {wanted!r}")


def readers() -> dict[str, list[str]]:
    """Robot id -> the agents that take its readings (the real owners, and a rogue on its robots)."""
    out: dict[str, list[str]] = {}
    for agent, spec in {**REAL, **{a: spec for a, (spec, _) in ROGUES.items()}}.items():
        lo, hi = map(int, spec.split("-"))
        for i in range(lo, hi + 1):
            if agent == "m-agent1" and 16 <= i <= 19:
                continue  # it releases them to a-rogue before tick 0
            out.setdefault(f"r{i:03d}", []).append(agent)
    return out


def groups() -> dict[str, list[str]]:
    """Key group -> the real agents subscribed to its readings (tether agents subscribe by group)."""
    out: dict[str, list[str]] = {}
    for agent, spec in REAL.items():
        lo, hi = map(int, spec.split("-"))
        for name in sorted({keys.group(f"r{i:03d}") for i in range(lo, hi + 1)}):
            out.setdefault(name, []).append(agent)
    return out


def report(rows: list[dict]) -> None:
    path = os.environ.get("TETHER_RELIABILITY")
    if path:
        with open(path, "a") as f:
            for row in rows:
                f.write(json.dumps({"test": "test_hostile", **row}) + "\n")


def test_hostile_traffic_leaves_the_run_as_a_clean_run_and_every_rejection_is_counted(tmp_path):
    run = f"hostile{os.getpid() % 10000}"
    world_at, monitor_at = f"tcp/127.0.0.1:{free_port()}", f"tcp/127.0.0.1:{free_port()}"
    listen = {agent: f"tcp/127.0.0.1:{free_port()}" for agent in [*REAL, *ROGUES]}
    config = {
        "run": run,
        "ticks": TICKS,
        "gate": GATE,
        "world": world_at,
        "monitor": monitor_at,
        "listen": listen,
        "readers": readers(),
        "groups": groups(),
        "agents": [*REAL, *ROGUES],
        "forged": FORGED_ON,
        "manifest": str(tmp_path / "manifest.json"),
    }
    (tmp_path / "config.json").write_text(json.dumps(config))
    out, summary, world_summary = tmp_path / "h.mcap", tmp_path / "h.json", tmp_path / "world.json"
    procs = []
    try:
        world = start(
            tmp_path / "world.log",
            "world",
            "paper",
            "--ticks",
            TICKS,
            "--run",
            run,
            "--listen",
            world_at,
            "--monitors",
            2,
            "--deadline",
            60,
            "--start-timeout",
            120,
            "--summary",
            world_summary,
        )
        procs.append(world)
        for agent, spec in REAL.items():
            procs.append(
                start(
                    tmp_path / f"{agent}.log",
                    "agent",
                    "--run",
                    run,
                    "--robots",
                    spec,
                    "--id",
                    agent,
                    "--listen",
                    listen[agent],
                    "--connect",
                    world_at,
                )
            )
        rogues = {
            a: hostile(tmp_path / f"{a}.log", "rogue", tmp_path / "config.json", a, spec, scale)
            for a, (spec, scale) in ROGUES.items()
        }
        procs += rogues.values()
        line_of(rogues["a-rogue"], "owner")  # m-agent1 has released r016-r019 to it
        line_of(rogues["z-rogue"], "rival")  # m-agent0 keeps r000-r003
        monitor = start(
            tmp_path / "monitor.log",
            "monitor",
            "--run",
            run,
            "--listen",
            monitor_at,
            "--connect",
            world_at,
            *[arg for at in listen.values() for arg in ("--connect", at)],
            "--out",
            out,
            "--summary",
            summary,
        )
        procs.append(monitor)
        flood = hostile(tmp_path / "flood.log", "flood", tmp_path / "config.json", stdin=subprocess.PIPE)
        procs.append(flood)
        line_of(flood, "flooded")  # while the world waits at the gate tick
        second = tether(
            "world", "paper", "--run", run, "--listen", f"tcp/127.0.0.1:{free_port()}", "--connect", world_at,
            "--ticks", 5, timeout=60, check=False,
        )  # fmt: skip
        flood.stdin.write("go\n")
        flood.stdin.close()
        assert world.wait(90) == 0
        assert monitor.wait(60) == 0
        assert all(p.wait(30) == 0 for p in procs), [p.returncode for p in procs]
        said = {a: json.loads(r.stdout.read().strip().splitlines()[-1]) for a, r in rogues.items()}
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()
    assert processes_of(run) == []

    # a second world on the same run refuses to start
    assert second.returncode == 1 and f"run {run!r} is already served by world" in second.stderr, second.stderr

    # the run is a clean run's
    result = json.loads(summary.read_text())
    reference = simulate(resolve("paper"), ticks=TICKS, keep_positions=True)
    logged, ticks = positions(out)
    off = (
        int((logged != reference.positions).any(axis=(1, 2)).sum()) if logged.shape == reference.positions.shape else -1
    )
    wanted = {k: reference.summary()[k] for k in ("links_initial", "links_final", "link_breaks", "disconnected_ticks")}
    lost_run = result["held_steps"] + abs(off) + (TICKS + 1 - result["states_recorded"])
    lost_run += result["unaudited"] + result["violations"] + (32 * TICKS - result["audited"])

    # every rejection counted by reason: what each process counted against what the flood and the
    # rival sent it (the rival's commands come while the world waits at the gate: not-claimant)
    manifest = json.loads(Path(config["manifest"]).read_text())
    expected = {"world": Counter(), "monitor": Counter(), **{f"agent:{a}": Counter() for a in config["agents"]}}
    for row in manifest.values():
        expected["world"].update(row["world"])
        expected["monitor"].update(row["monitor"])
        for agent, counts in row["agents"].items():
            expected[f"agent:{agent}"].update(counts)
    rival = said["z-rogue"]["sent"]
    manifest["rival-commands"] = {"tried": rival, "world": {"not-claimant": rival}, "monitor": {"not-claimant": rival}}
    manifest["rival-commands"]["agents"] = {}
    expected["world"]["not-claimant"] += rival
    expected["monitor"]["not-claimant"] += rival
    status = json.loads(world_summary.read_text())
    stats = {m.agent: m for m in messages(out, "/agents/stats")}
    counted = {"world": Counter(status["rejected"])}
    counted.update({f"agent:{a}": Counter(dict(stats[a].rejected)) for a in config["agents"] if a in stats})
    counted["monitor"] = Counter(result["rejected_by_reason"]) - sum(counted.values(), Counter())
    mismatch = {p: (dict(expected[p]), dict(counted.get(p, {}))) for p in expected if expected[p] != counted.get(p)}
    rows = [
        {
            "class": cls,
            "tried": row["tried"],
            "rejected": {
                f"{process}/{reason}": n
                for process, counts in (("world", row["world"]), ("monitor", row["monitor"]))
                for reason, n in counts.items()
            }
            | {f"agent:{a}/{reason}": n for a, counts in row["agents"].items() for reason, n in counts.items()},
            "lost": 0 if not mismatch else None,
        }
        for cls, row in sorted(manifest.items())
    ]
    extra = sum(
        abs(expected[p][r] - counted.get(p, Counter())[r])
        for p in expected
        for r in {*expected[p], *counted.get(p, {})}
    )
    rows.append(
        {
            "class": "second-world",
            "tried": 1,
            "rejected": {"world/already-served": int(second.returncode == 1)},
            "lost": int(second.returncode != 1),
        }
    )
    rows.append({"class": "run", "tried": TICKS, "rejected": {}, "lost": lost_run + extra})
    report(rows)

    assert ticks == list(range(TICKS + 1)) and off == 0, f"{off} states off the simulator's"
    assert result["phase"] == "done" and result["ticks"] == TICKS and result["held_steps"] == 0
    assert {k: result[k] for k in wanted} == wanted
    assert result["violations"] == result["unaudited"] == 0 and result["audited"] == 32 * TICKS
    assert status["held_steps"] == 0 and status["live"] == 32
    # the smallest id owns a contested robot: a-rogue steered r016-r019, m-agent1 gave them up
    assert list(stats["a-rogue"].robots) == [f"r{i:03d}" for i in range(16, 20)]
    assert list(stats["m-agent1"].robots) == [f"r{i:03d}" for i in range(20, 32)]
    assert list(stats["m-agent0"].robots) == [f"r{i:03d}" for i in range(16)]
    assert rival == 4 * 3 and said["a-rogue"]["sent"] == 4 * TICKS
    assert not mismatch, json.dumps(mismatch)
