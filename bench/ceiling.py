"""The ceiling: a lean raw-zenoh lockstep of tether's exact message pattern and process layout,
with no steering work. One reading and one command per robot per tick on per-robot keys,
K agent processes, and a passive subscriber to all traffic standing in for the monitor.

    python -m bench.ceiling --robots N --agents K --ticks T   (prints one JSON line)"""

from __future__ import annotations

import argparse
import json
import struct
import subprocess
import sys
import time

import zenoh

from tether import bus
from tether.launch import blocks, free_port
from tether.options import indices
from tether.profile import peak_rss_mb
from tether.wire import keys

READING_BYTES = 8 + 16 * 10 + 40  # tick + ~10 neighbours (range, bearing) + framing, as tether's
COMMAND_BYTES = 8 + 16 + 40


def control(run: str, name: str) -> str:
    """The harness's own start/stop keys, beside the run's real ones (never used by tether)."""
    return f"{keys.ROOT}/{run}/bench/{name}"


def payload(tick: int, size: int) -> bytes:
    return struct.pack("<q", tick) + bytes(size - 8)


def tick_of(sample) -> int:
    return struct.unpack_from("<q", sample.payload.to_bytes())[0]


def conf(listen: list[str], connect: list[str]) -> zenoh.Config:
    return bus.config("peer", listen, connect)


def world(args) -> dict:
    run, n = args.run, args.robots
    with bus.open_session(conf([args.listen], [])) as session:
        rids = [keys.rid(i, n) for i in range(n)]
        declared = bus.declare_keys(session, (keys.command(run, rid) for rid in rids))  # noqa: F841 (kept alive)
        pubs = [bus.publisher(session, keys.reading(run, rid)) for rid in rids]
        commands = bus.subscriber(session, keys.commands(run))
        ready = session.liveliness().declare_subscriber(control(run, "*"), zenoh.handlers.FifoChannel(64), history=True)
        seen: set[str] = set()
        until = time.monotonic() + 60 + 0.05 * n  # declarations cost more with N
        while len(seen) < args.agents + 1 and time.monotonic() < until:
            seen.update(str(s.key_expr) for s in bus.drain(ready))
            time.sleep(0.01)
        if len(seen) < args.agents + 1:
            raise SystemExit(f"only {len(seen)} of {args.agents + 1} peers were ready")
        time.sleep(0.2)
        bus.settle()
        idle, started, cpu = bus.Idle(), time.perf_counter(), 0.0
        for tick in range(args.ticks + args.warmup):
            if tick == args.warmup:
                started, cpu = time.perf_counter(), time.process_time()
            body = payload(tick, READING_BYTES)
            for pub in pubs:
                pub.put(body)
            answered = 0
            while answered < n:
                got = bus.drain(commands)
                answered += sum(1 for s in got if tick_of(s) == tick)
                idle.busy() if got else idle.wait()
        seconds, cpu = time.perf_counter() - started, time.process_time() - cpu
        session.put(control(run, "done"), b"", congestion_control=zenoh.CongestionControl.BLOCK)
        time.sleep(0.3)
    return {
        "ticks": args.ticks,
        "seconds": seconds,
        "ticks_per_second": args.ticks / seconds,
        "peak_rss_mb": peak_rss_mb(),
        "cpu_seconds": cpu,
    }


def agent(args) -> dict:
    run, n = args.run, args.robots
    with bus.open_session(conf(["tcp/127.0.0.1:0"], args.connect)) as session:
        mine = indices(args.mine)
        subs = [bus.subscriber(session, keys.reading(run, keys.rid(i, n)), 1024) for i in mine]
        pubs = [bus.publisher(session, keys.command(run, keys.rid(i, n))) for i in mine]
        done = bus.subscriber(session, control(run, "done"), 4)
        token = session.liveliness().declare_token(control(run, f"agent{args.mine}"))
        bus.settle()
        idle, cpu = bus.Idle(), None
        while done.try_recv() is None:
            busy = False
            for sub, pub in zip(subs, pubs):
                for sample in bus.drain(sub):
                    pub.put(payload(tick_of(sample), COMMAND_BYTES))
                    busy = True
            if busy and cpu is None:
                cpu = time.process_time()  # its cost starts with the first reading, as tether's agents'
            idle.busy() if busy else idle.wait()
        token.undeclare()
    return {"cpu_seconds": time.process_time() - (cpu or time.process_time())}


def monitor(args) -> dict:
    run, n = args.run, args.robots
    with bus.open_session(conf([args.listen], args.connect)) as session:
        rids = [keys.rid(i, n) for i in range(n)]
        declared = bus.declare_keys(  # noqa: F841 (kept alive)
            session, (key for rid in rids for key in (keys.reading(run, rid), keys.command(run, rid)))
        )
        traffic = bus.subscriber(session, keys.everything(run))
        done = bus.subscriber(session, control(run, "done"), 4)
        token = session.liveliness().declare_token(control(run, "monitor"))
        bus.settle()
        idle, cpu = bus.Idle(), None
        while done.try_recv() is None:
            got = bus.drain(traffic)
            if got and cpu is None:
                cpu = time.process_time()  # from the first message, as tether's monitor counts from its first state
            idle.busy() if got else idle.wait()
        token.undeclare()
    return {"cpu_seconds": time.process_time() - (cpu or time.process_time())}


def run(robots: int, agents: int, ticks: int, warmup: int = 3) -> dict:
    """Start the layout as fresh processes and return the world's measurement."""
    name, world_at, monitor_at = f"ceiling{free_port()}", f"tcp/127.0.0.1:{free_port()}", f"tcp/127.0.0.1:{free_port()}"
    base = [sys.executable, "-m", "bench.ceiling", "--run", name, "--robots", str(robots)]
    world_p = subprocess.Popen(
        [*base, "world", "--listen", world_at, "--agents", str(agents), "--ticks", str(ticks), "--warmup", str(warmup)],
        stdout=subprocess.PIPE,
        text=True,
    )
    others = [
        subprocess.Popen(
            [*base, "monitor", "--listen", monitor_at, "--connect", world_at], stdout=subprocess.PIPE, text=True
        )
    ]
    others += [
        subprocess.Popen(
            [*base, "agent", "--mine", spec, "--connect", world_at, "--connect", monitor_at],
            stdout=subprocess.PIPE,
            text=True,
        )
        for spec in blocks(robots, agents)
    ]
    try:
        out, _ = world_p.communicate(timeout=1800)
        result = json.loads(out.strip().splitlines()[-1])
        cpu = {"world": result["cpu_seconds"], "monitor": 0.0, "agents": 0.0}
        for k, p in enumerate(others):
            text, _ = p.communicate(timeout=600)
            cpu["monitor" if k == 0 else "agents"] += json.loads(text.strip().splitlines()[-1])["cpu_seconds"]
    finally:
        for p in (world_p, *others):
            if p.poll() is None:
                p.kill()
                p.wait()
    result["cpu_seconds"] = cpu  # each process's CPU time over the ticks (start-up excluded)
    result["cpu_ms_per_tick"] = 1e3 * sum(cpu.values()) / ticks
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--run", default="ceiling")
    parser.add_argument("--robots", type=int, default=32)
    sub = parser.add_subparsers(dest="role")
    w = sub.add_parser("world")
    w.add_argument("--listen", required=True)
    w.add_argument("--agents", type=int, default=2)
    w.add_argument("--ticks", type=int, default=200)
    w.add_argument("--warmup", type=int, default=3)
    a = sub.add_parser("agent")
    a.add_argument("--mine", required=True)
    a.add_argument("--connect", action="append", default=[])
    m = sub.add_parser("monitor")
    m.add_argument("--listen", required=True)
    m.add_argument("--connect", action="append", default=[])
    parser.add_argument("--agents", type=int, default=2, dest="layout_agents")
    parser.add_argument("--ticks", type=int, default=200, dest="layout_ticks")
    args = parser.parse_args()
    if args.role == "world":
        print(json.dumps(world(args)), flush=True)
    elif args.role == "agent":
        print(json.dumps(agent(args)), flush=True)
    elif args.role == "monitor":
        print(json.dumps(monitor(args)), flush=True)
    else:
        print(json.dumps(run(args.robots, args.layout_agents, args.layout_ticks)))


if __name__ == "__main__":
    main()
