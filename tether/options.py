"""The one validation path of every command: the scenario with its overrides, the run's name, the
numbers and the output files, checked before anything starts. Every problem is one line naming
the field or the option (ScenarioError, OptionError)."""

from __future__ import annotations

import math
import os
import tomllib
from pathlib import Path

from tether.errors import OptionError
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


def rate(value: float, option: str) -> float:
    if not (math.isfinite(value) and value > 0):
        raise OptionError(option, f"must be a positive number of ticks per second, got {value:g}")
    return value


def count(value: int, option: str, low: int, high: int | None = None) -> int:
    if value < low or (high is not None and value > high):
        span = f"in [{low}, {high}]" if high is not None else f">= {low}"
        raise OptionError(option, f"must be {span}, got {value}")
    return value


def _writable_folder(path: Path, option: str) -> None:
    """The folder `path` goes in exists (it is made if need be) and takes new files."""
    folder = path if option == "--plots" else path.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OptionError(option, f"cannot write {path}: {exc.strerror}") from None
    if not os.access(folder, os.W_OK | os.X_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise OptionError(option, f"cannot write {path}: permission denied")


def outputs(out: Path | None = None, summary: Path | None = None, plots: Path | None = None) -> None:
    """The files a command will write: an MCAP log, a JSON summary, a folder of figures. Each in a
    writable place, none the same file as another, the log ending in .mcap, the figures' folder
    not an existing file. Folders are made only once every check before has passed."""
    named = {"--out": out, "--summary": summary, "--plots": plots}
    given = {option: Path(path).resolve() for option, path in named.items() if path is not None}
    if out is not None and Path(out).suffix != MCAP:
        raise OptionError("--out", f"the log is an MCAP file: give a name ending in {MCAP}, not {out}")
    if plots is not None and given["--plots"].exists() and not given["--plots"].is_dir():
        raise OptionError("--plots", f"{plots} is a file: give a folder for the figures")
    seen: dict[Path, str] = {}
    for option, path in given.items():
        if path in seen:
            raise OptionError(option, f"{path} is also {seen[path]}: the one would overwrite the other")
        seen[path] = option
        if path.is_dir() and option != "--plots":
            raise OptionError(option, f"{path} is a folder, not a file")
    for option, path in given.items():
        _writable_folder(path, option)


def indices(spec: str, option: str = "--robots", total: int | None = None) -> list[int]:
    """'0-15,20,22-23' -> [0, ..., 15, 20, 22, 23] (robots, seeds); each below `total` if given."""
    found: list[int] = []
    for part in filter(None, (p.strip() for p in spec.split(","))):
        lo, dash, hi = part.partition("-")
        if not lo.isdigit() or (dash and not hi.isdigit()):
            raise OptionError(option, f"bad range {part!r}: use forms like 0-15,20")
        first, last = int(lo), int(hi or lo)
        if last < first:
            raise OptionError(option, f"bad range {part!r}: end before start")
        if total is not None and last >= total:
            raise OptionError(option, f"{last} is out of range: there are {total}")
        found.extend(range(first, last + 1))
    if not found:
        raise OptionError(option, f"nothing in {spec!r}")
    return found


def live(text: str) -> tuple[str, int]:
    """--live '[HOST:]PORT' -> (host, port): the host is loopback unless given, so nothing listens
    on another address unless asked; port 0 lets the system choose."""
    host, _, port = text.rpartition(":")
    if not port.isdigit() or not 0 <= int(port) < 65536:
        raise OptionError("--live", f"give [HOST:]PORT, e.g. 8765 or 0.0.0.0:8765, not {text!r}")
    return host or "127.0.0.1", int(port)
