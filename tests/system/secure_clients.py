"""Clients of the secure profile's router for tests/system/test_secure.py, run on a host with
`ip netns exec`. Each prints one JSON line on stdout.

    python secure_clients.py connect ENDPOINT CONFIG...
        try to open a client session with each zenoh config; [{"config", "opened", "error"}]

    python secure_clients.py forge ROLE RUN ENDPOINT CONFIGS FROM TO
        during a run, forge for every tick in [FROM, TO) under the credential of ROLE:
          agent:   the reading of robot r000 and the world's state, for the current tick;
          monitor: the command of robot r000 for the current tick, in its claimant's name, and an
                   agent's `commands` of the current tick (on agent `probe`'s key, in its name).
        Each forgery is a well-formed message made from the legitimate one of the same key (or of
        the tick before, for a command: r000's row of its agent's `commands`), with other numbers:
        it would be judged (taken, or rejected) if it arrived.
        Probes in sessions of their own watch what arrives: `monitor` (the monitor's credential,
        the whole run), `world` (the world's credential, the commands, as the world subscribes to both keys),
        `agent` (an agent's credential, r000's readings). The forger also puts one message it is
        allowed to on run `ctl` (not the run's), and the monitor probe must see it: a control that
        its session is connected and routed. The probe holds a monitor token, so a world started
        with one monitor more waits for it; it leaves once the run is done.
        CONFIGS is a folder of world.json5, agent.json5 and monitor.json5.
"""

import json
import sys
import time
from pathlib import Path

import msgpack
import numpy as np
import zenoh

from tether import bus
from tether.wire import Target, keys

ROBOT = "r000"  # the forged robot (robot 0 exists in every run)
CTL = "ctl"  # the control run: a key the forger may put on, outside the real run
SOURCE = "secure-probe"  # the source of the forger's target


def session(config: Path, endpoint: str) -> zenoh.Session:
    return zenoh.open(bus.config("client", [], [endpoint], config))


def connect(endpoint: str, *configs: str) -> list[dict]:
    out = []
    for config in configs:
        try:
            opened = session(Path(config), endpoint)
        except zenoh.ZError as exc:
            out.append({"config": Path(config).name, "opened": False, "error": str(exc)[:300]})
            continue
        opened.close()
        out.append({"config": Path(config).name, "opened": True, "error": ""})
    return out


def unpacked(payload: bytes) -> dict:
    try:
        data = msgpack.unpackb(payload, raw=False)
    except Exception:  # the control message, say
        return {}
    return data if isinstance(data, dict) else {}


def packed(data: dict) -> bytes:
    return msgpack.packb(data, use_bin_type=True)


def shifted(raw: bytes, by: float) -> bytes:
    return (np.frombuffer(raw, "<f8") + by).astype("<f8").tobytes()


def has_robot(data: dict) -> bool:
    """Whether an agent's `commands` message steers robot 0 (ROBOT)."""
    robots = data.get("robots")
    return isinstance(robots, bytes) and 0 in np.frombuffer(robots, "<i8")


def ours(key: str, payload: bytes) -> bool:
    """Whether a message is a command of ROBOT: its own, or a row of an agent's `commands`."""
    return key.endswith(f"/{ROBOT}/command") or (key.endswith("/commands") and has_robot(unpacked(payload)))


class Probe:
    """A subscriber in a session of its own: every (key, payload) it takes in."""

    def __init__(self, config: Path, endpoint: str, *exprs: str):
        self.session = session(config, endpoint)
        self.subs = [bus.subscriber(self.session, expr) for expr in exprs]
        self.seen: list[tuple[str, bytes]] = []

    def take(self) -> list[tuple[str, bytes]]:
        new = [(str(s.key_expr), s.payload.to_bytes()) for sub in self.subs for s in bus.drain(sub)]
        self.seen += new
        return new

    def close(self) -> None:
        for sub in self.subs:
            sub.undeclare()
        self.session.close()


def forge(role: str, run: str, endpoint: str, configs: str, first: str, last: str) -> dict:
    folder, ticks = Path(configs), range(int(first), int(last))
    reading, state, command = keys.reading(run, ROBOT), keys.state(run), keys.command(run, ROBOT)
    monitor = Probe(folder / "monitor.json5", endpoint, keys.everything("*"))
    batch = keys.agent_commands(run, "probe")
    world = Probe(folder / "world.json5", endpoint, keys.commands(run), keys.agents_commands(run))
    agent = Probe(folder / "agent.json5", endpoint, reading)
    forger = session(folder / f"{role}.json5", endpoint)
    target = keys.target(run, "probe")
    publishers = {
        key: bus.publisher(forger, key) for key in ((reading, state) if role == "agent" else (command, batch))
    }
    publishers[target] = bus.publisher(forger, target)
    control = (keys.command(CTL, ROBOT), b"control") if role == "agent" else (keys.target(CTL, "probe"), b"control")
    time.sleep(0.5)  # the routes of the probes' subscribers reach the forger
    token = monitor.session.liveliness().declare_token(keys.monitor(run, "probe"))
    forged: list[tuple[str, bytes]] = []
    matched: list[bool] = []
    answered: set[tuple[str, int]] = set()
    last_command, done, until = None, False, time.monotonic() + 60
    while not done and time.monotonic() < until:
        world.take(), agent.take()
        for key, payload in monitor.take():
            data = unpacked(payload)
            if key.endswith("/commands") and has_robot(data):
                last_command = data
            if key == keys.status(run) and data.get("phase") in ("done", "aborted"):
                done = True
            if data.get("tick") not in ticks or (key, data["tick"]) in answered:
                continue  # forge once for each legitimate message (a forgery that came back is no cue)
            answered.add((key, data["tick"]))
            fakes = []
            if role == "agent" and key == reading:
                fakes.append((reading, packed({**data, "ranges": shifted(data["ranges"], -0.25)})))
            if role == "agent" and key == state:
                fakes.append((state, packed({**data, "positions": shifted(data["positions"], 1.0)})))
            if role == "monitor" and key == state and last_command is not None:
                step = np.full(last_command["dim"], 1e-3, "<f8").tobytes()
                own = {k: last_command[k] for k in ("v", "dim", "agent")}
                fakes.append((command, packed({**own, "kind": "command", "tick": data["tick"], "step": step})))
                steps = shifted(last_command["steps"], 1e-3)
                fakes.append((batch, packed({**last_command, "tick": data["tick"], "agent": "probe", "steps": steps})))
            if fakes and data["tick"] == ticks[0]:
                forger.put(*control)
                publishers[target].put(Target(np.zeros(3), SOURCE).encode())  # 3 numbers: refused in 2D
            for at, fake in fakes:
                # a client's publisher sends only once the router has told it of a subscriber: with
                # one, the put leaves this host, and only the router can drop it
                matched.append(publishers[at].matching_status.matching)
                publishers[at].put(fake)
                forged.append((at, fake))
        time.sleep(1e-3)
    time.sleep(1.0)  # anything still on its way arrives
    for probe in (monitor, world, agent):
        probe.take()
    token.undeclare()
    fakes = set(forged)
    result = {
        "done": done,
        "forged": sorted({key for key, _ in forged}),
        "forged_count": len(forged),
        "sent": all(matched),
        "control_seen": control in monitor.seen,
        "target_decisions": [
            [data.get("source"), data.get("accepted")]
            for data in (unpacked(payload) for key, payload in monitor.seen if key == keys.retargeted(run))
            if data.get("source") == SOURCE
        ],
        "arrived": {
            name: sorted({key for key, payload in probe.seen if (key, payload) in fakes})
            for name, probe in (("monitor", monitor), ("world", world), ("agent", agent))
        },
        "legit": {
            "monitor_states": sum(key == state for key, _ in monitor.seen),
            "monitor_readings": sum(key == reading for key, _ in monitor.seen),
            "monitor_commands": sum(ours(key, payload) for key, payload in monitor.seen if (key, payload) not in fakes),
            "world_commands": sum(ours(key, payload) for key, payload in world.seen if (key, payload) not in fakes),
            "agent_readings": sum(key == reading for key, _ in agent.seen),
        },
    }
    for pub in publishers.values():
        pub.undeclare()
    forger.close()
    for probe in (monitor, world, agent):
        probe.close()
    return result


if __name__ == "__main__":
    mode, *args = sys.argv[1:]
    print(json.dumps({"connect": connect, "forge": forge}[mode](*args)), flush=True)
