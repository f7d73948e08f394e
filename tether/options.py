"""The one validation path of every command: the scenario with its overrides, the run's name, the
numbers and the output files, checked before anything starts. Every problem is one line naming
the field or the option (ScenarioError, OptionError)."""

from __future__ import annotations

import math
import os
import tempfile
import tomllib
from pathlib import Path

from tether.errors import OptionError, shown
from tether.scenario import resolve
from tether.scenario.checks import WIRE_INT
from tether.scenario.model import Scenario
from tether.wire import keys

MCAP = ".mcap"


def scenario(name: str, **overrides) -> Scenario:
    """A built-in or a TOML file with the overrides that are given (None: the scenario's own),
    validated as the file's own fields are (ticks, seed, robots, bound, cost, noise, ...)."""
    return resolve(name, **{k: v for k, v in overrides.items() if v is not None})


def settings(given, option: str) -> dict:
    """KEY=VALUE settings (--law-set, --set) -> {key: value}; a value is read as TOML (0.05, 3,
    true, "text"), else taken as text."""
    found: dict = {}
    for item in given or ():
        key, eq, text = str(item).partition("=")
        key = key.strip()
        if not eq or not key:
            raise OptionError(option, f"give KEY=VALUE, not {item!r}")
        try:
            found[key] = tomllib.loads(f"v = {text.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            found[key] = text.strip()
    return found


def name(value: str, option: str = "--run") -> str:
    try:
        return keys.check_name(value, "name")
    except ValueError as exc:
        raise OptionError(option, str(exc)) from None


def seed(value: int | None, option: str) -> int | None:
    if value is not None and not 0 <= value <= WIRE_INT:
        raise OptionError(option, f"must be in [0, {WIRE_INT}], got {value}")
    return value


def seconds(value: float, option: str) -> float:
    if not (math.isfinite(value) and value > 0):
        raise OptionError(option, f"must be a positive number of seconds, got {value:g}")
    return value


def deadline(text: str, option: str = "--deadline") -> float:
    """--deadline SECONDS or none: how long a tick waits for its commands; none (math.inf): for
    the command of every robot with a live controller, so no step is held for lateness and the
    run is its seed's whatever the load (a local run); seconds: a deployment's bound on a tick."""
    if text.strip().lower() == "none":
        return math.inf
    try:
        value = float(text)
    except ValueError:
        raise OptionError(option, f"give a number of seconds or none, not {shown(text)!r}") from None
    if math.isinf(value):
        return math.inf
    return seconds(value, option)


def rate(value: float, option: str) -> float:
    if not (math.isfinite(value) and value > 0):
        raise OptionError(option, f"must be a positive number of ticks per second, got {value:g}")
    return value


def count(value: int, option: str, low: int, high: int | None = None) -> int:
    if value < low or (high is not None and value > high):
        span = f"in [{low}, {high}]" if high is not None else f">= {low}"
        raise OptionError(option, f"must be {span}, got {value}")
    return value


def _writable_folder(path: Path, option: str, folder: bool = False) -> None:
    """The folder `path` goes in (or `path` itself, for a `folder`) exists (it is made if need
    be) and takes a new file, tried for real (a probe file made and removed there: permissions,
    a read-only or pseudo file system, whatever refuses it); an existing file opens for writing."""
    where = path if folder else path.parent
    try:
        where.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".tether-probe-", dir=where)
        os.close(fd)
        os.unlink(probe)
        if not folder and path.exists():
            with open(path, "ab"):
                pass
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise OptionError(option, f"cannot write {shown(str(path))}: {reason}") from None


def outputs(
    out: Path | None = None, summary: Path | None = None, plots: Path | None = None, logs: Path | None = None
) -> None:
    """The files a command will write: an MCAP log, a JSON summary, a folder of figures, a folder
    of the processes' logs (`tether run`'s, named after --out). Each in a writable place, none the
    same file as another, the log ending in .mcap, a folder not an existing file. Folders are made
    only once every check before has passed."""
    named = {"--out": out, "--summary": summary, "--plots": plots}
    given = {option: Path(path).resolve() for option, path in named.items() if path is not None}
    if out is not None and Path(out).suffix != MCAP:
        raise OptionError("--out", f"the log is an MCAP file: give a name ending in {MCAP}, not {shown(str(out))}")
    folders = {"--plots": plots, "--out": logs}
    for option, folder in folders.items():
        if folder is not None and Path(folder).exists() and not Path(folder).is_dir():
            what = "the figures" if option == "--plots" else "the processes' logs"
            raise OptionError(option, f"{shown(str(folder))} is a file: give a place for a folder of {what}")
    seen: dict[Path, str] = {}
    for option, path in given.items():
        if path in seen:
            raise OptionError(option, f"{shown(str(path))} is also {seen[path]}: the one would overwrite the other")
        seen[path] = option
        if path.is_dir() and option != "--plots":
            raise OptionError(option, f"{shown(str(path))} is a folder, not a file")
    for option, path in given.items():
        _writable_folder(path, option, folder=option == "--plots")
    if logs is not None:
        _writable_folder(Path(logs), "--out", folder=True)


def indices(spec: str, option: str = "--robots", total: int | None = None) -> list[int]:
    """'0-15,20,22-23' -> [0, ..., 15, 20, 22, 23] (robots, seeds); each below `total` if given."""
    found: list[int] = []
    for part in filter(None, (p.strip() for p in spec.split(","))):
        lo, dash, hi = part.partition("-")
        if not lo.isdigit() or (dash and not hi.isdigit()):
            raise OptionError(option, f"bad range {shown(part)!r}: use forms like 0-15,20")
        first, last = int(lo), int(hi or lo)
        if last < first:
            raise OptionError(option, f"bad range {shown(part)!r}: end before start")
        if total is not None and last >= total:
            raise OptionError(option, f"{last} is out of range: there are {total}")
        found.extend(range(first, last + 1))
    if not found:
        raise OptionError(option, f"nothing in {shown(spec)!r}")
    return found


def live(text: str) -> tuple[str, int]:
    """--live '[HOST:]PORT' -> (host, port): the host is loopback unless given, so nothing listens
    on another address unless asked; port 0 lets the system choose."""
    host, _, port = text.rpartition(":")
    if not port.isdigit() or not 0 <= int(port) < 65536:
        raise OptionError("--live", f"give [HOST:]PORT, e.g. 8765 or 0.0.0.0:8765, not {shown(text)!r}")
    return host or "127.0.0.1", int(port)


ENDPOINT_PROTOCOLS = ("tcp", "udp")  # what `tether run`'s processes reach each other over, with no config file


def endpoint(text: str, option: str = "--endpoint") -> str:
    """`tether run --endpoint PROTO/HOST:PORT`, where its world listens and its agents and monitor
    connect: tcp or udp, a host that resolves, a port in [1, 65535] (0 would leave the others no
    port to connect to), and a form zenoh takes (bus.config)."""
    import socket

    from tether import bus
    from tether.errors import ConfigError

    usage = f"give PROTO/HOST:PORT with PROTO {' or '.join(ENDPOINT_PROTOCOLS)}, e.g. tcp/127.0.0.1:7447"
    protocol, slash, rest = text.partition("/")
    host, colon, port = rest.split("?")[0].split("#")[0].rpartition(":")
    if not slash or protocol not in ENDPOINT_PROTOCOLS or not colon or not host:
        raise OptionError(option, f"{usage}, not {shown(text)!r}")
    if not port.isdigit() or not 1 <= int(port) <= 65535:
        raise OptionError(option, f"the port must be in [1, 65535], got {shown(port)!r}")
    try:
        socket.getaddrinfo(host.strip("[]"), int(port))
    except (OSError, UnicodeError) as exc:
        raise OptionError(
            option, f"host {shown(host)!r} does not resolve: {getattr(exc, 'strerror', None) or exc}"
        ) from None
    try:
        bus.config(listen=[text], connect=[text])
    except ConfigError:
        raise OptionError(option, f"{usage}, not {shown(text)!r}") from None
    return text
